"""Layout parameters (YAML ``arena:``): the explicit, arena A and arena C models.

:data:`LayoutParams` is the union the arena validates, chosen by ``kind:`` (arena A when
omitted); :func:`layout_names` gives the landmark names a layout will have before anything is
drawn (the manipulations are checked against them).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Discriminator, Field, NonNegativeFloat, PositiveFloat, Tag, model_validator

from neurosim.plugin import Params

from .geometry import inside, is_convex
from .hues import check_hues

Vec2 = tuple[float, float]


class LandmarkSpec(Params):
    """One landmark of an explicit layout.

    Attributes
    ----------
    name : str
        Unique identity (used by manipulations and in the trace).
    position : (float, float)
        Centre in m.
    hue_deg : float, optional
        Hue in degrees; by default landmark ``j`` of ``L`` gets ``(j + 1/2) * 360 / L``.
    """

    name: str = Field(min_length=1)
    position: Vec2
    hue_deg: float | None = None


class LandmarkGroup(Params):
    """A group of landmarks placed at random within an x range (arena C).

    Attributes
    ----------
    names : tuple of str
        One landmark per name.
    x_range : (float, float)
        Centres are drawn uniformly with ``x_range[0] <= x <= x_range[1]``.
    """

    names: tuple[str, ...]
    x_range: Vec2


class _ArenaBase(Params):
    width: PositiveFloat = 3.0
    height: PositiveFloat = 3.0
    nest_radius: PositiveFloat = 0.10
    feeder_radius: PositiveFloat = 0.05
    landmark_radius: PositiveFloat = 0.04


class ExplicitLayout(_ArenaBase):
    """A fully explicit layout (``kind: explicit``).

    Attributes
    ----------
    width, height : float
        Arena interior ``[0, width] x [0, height]`` in m.
    nest, feeder : (float, float)
        Disc centres; ``nest_radius`` 0.10 m and ``feeder_radius`` 0.05 m by default.
    landmark_radius : float
        Radius of every landmark cylinder (0.04 m).
    landmarks : list of LandmarkSpec
        Named landmarks.
    obstacles : list of polygons
        Each a list of at least three ``[x, y]`` vertices of a convex polygon.
    """

    kind: Literal["explicit"] = "explicit"
    nest: Vec2 = (0.4, 0.5)
    feeder: Vec2 = (2.45, 1.93)
    landmarks: tuple[LandmarkSpec, ...] = ()
    obstacles: tuple[tuple[Vec2, ...], ...] = ()

    @model_validator(mode="after")
    def _check(self) -> ExplicitLayout:
        _unique([lm.name for lm in self.landmarks])
        w, h, r = self.width, self.height, self.landmark_radius
        # everything must stand inside the walls: the camera treats walls as the background
        for lm in self.landmarks:
            x, y = lm.position
            if not inside(x, y, w, h, r):
                raise ValueError(f"landmark {lm.name} at ({x}, {y}) is not inside the arena")
        for k, poly in enumerate(self.obstacles):
            if len(poly) < 3 or not is_convex(np.asarray(poly, dtype=float)):
                raise ValueError(f"obstacle {k} must be a convex polygon with >= 3 vertices")
            if any(not inside(x, y, w, h) for x, y in poly):
                raise ValueError(f"obstacle {k} reaches outside the arena")
        for what, (x, y) in (("nest", self.nest), ("feeder", self.feeder)):
            if not inside(x, y, w, h):
                raise ValueError(f"the {what} ({x}, {y}) is outside the arena")
        return self


class ArenaALayout(_ArenaBase):
    """Arena A of the landmark-stability experiment (``kind: A``, docs/model.md §4.1, §10.2).

    Attributes
    ----------
    nest : (float, float)
        Nest centre, (0.4, 0.5).
    feeder_distance, feeder_angle_deg : float
        Feeder at ``nest + feeder_distance * (cos a, sin a)``: 2.5 m at 35 deg.
    names : tuple of str
        Landmark names, ``L1 .. L10`` (``L10`` is the one the experiment keeps stable).
    hues_deg : tuple of float, optional
        One hue per landmark; default evenly spaced, ``(j + 1/2) * 360 / L``, snapped to
        ``hue_channel_deg``.
    hue_channel_deg : float
        As for arena C: default hues move to the nearest hue-channel centre (15 deg). The
        unsnapped 126, 234 and 306 deg of L4, L7, L9 lie 1.5 deg from a channel boundary
        (3 deg hue noise), so each could be either of two identities pass by pass. Snapped:
        15, 60, 90, 120, 165, 195, 240, 270, 300, 345 deg, >= 30 deg (2 channels) apart.
    band : float
        Maximum distance of a landmark centre from the nest-feeder line (0.8 m; §10.2 reports
        0.6 m as an alternative). The projection onto the route lies within [0, 1].
    min_separation : float
        Minimum centre distance between landmarks (0.35 m).
    min_goal_distance : float
        Minimum centre distance from the nest and feeder centres (0.3 m).
    wall_clearance : float
        Minimum gap between a landmark's rim and a wall (0.1 m) [DEFAULT].
    seed : int, optional
        Fixes the placement independently of the system seed; by default it is drawn from
        the system seed.
    max_tries : int
        Rejection-sampling attempts per landmark before giving up.
    """

    kind: Literal["A"] = "A"
    nest: Vec2 = (0.4, 0.5)
    feeder_distance: PositiveFloat = 2.5
    feeder_angle_deg: float = 35.0
    names: tuple[str, ...] = tuple(f"L{i}" for i in range(1, 11))
    hues_deg: tuple[float, ...] | None = None
    hue_channel_deg: NonNegativeFloat = 15.0
    band: PositiveFloat = 0.8
    min_separation: NonNegativeFloat = 0.35
    min_goal_distance: NonNegativeFloat = 0.3
    wall_clearance: NonNegativeFloat = 0.1
    seed: int | None = None
    max_tries: int = Field(default=100_000, ge=1)

    @model_validator(mode="after")
    def _check(self) -> ArenaALayout:
        _unique(self.names)
        check_hues(self.hues_deg, self.names, self.hue_channel_deg)
        return self


class ArenaCLayout(_ArenaBase):
    """Arena C of the manipulation/restoration task (``kind: C``, docs/model.md §4.3, §10.2).

    Attributes
    ----------
    width, height : float
        3.0 x 1.2 m.
    nest, feeder : (float, float)
        (2.8, 0.6) and (0.2, 0.6).
    obstacle_x : tuple of float
        Block centres along x: 0.8, 1.5, 2.2.
    obstacle_size : (float, float)
        Block width (along x) and depth from the wall: 0.2 x 0.45 m.
    first_obstacle_side : {"lower", "upper"}
        Wall of the first block; the others alternate.
    middle_names, middle_x, middle_offset : ...
        The fixed middle pair: ``M1, M2`` at x = 1.4 and 1.6, 0.18 m off the nest-feeder line.
    middle_side : {"auto", "lower", "upper"}
        Side of the line the pair sits on; ``auto`` is the side away from the block nearest
        to the pair, so the pair never touches a block.
    groups : tuple of LandmarkGroup
        Random groups: ``N1..N3`` in x [2.2, 2.6] and ``F1..F3`` in x [0.4, 0.8].
    band : float
        Random landmarks stay within this distance of the nest-feeder line (0.5 m).
    line_clearance : float
        ... and at least this far from it (0.12 m; the block tips are 0.15 m from the line),
        so that no landmark sits on the straight route [DEFAULT].
    min_separation, min_goal_distance : float
        Centre distances between landmarks (0.25 m) and to nest/feeder (0.3 m) [DEFAULT].
    obstacle_clearance, wall_clearance : float
        Rim-to-surface gaps to blocks (0.25 m) and walls (0.05 m) [DEFAULT]. A gap between a
        landmark and a block narrower than the robot's width plus the avoidance trigger on
        both sides (0.07 + 2 x 0.08 = 0.23 m) is a channel the robot can enter but not cross
        without AVOID firing on both sides; next to the route (the block tips are 0.15 m from
        it) such channels trapped memory-guided runs for minutes (the target lies behind the
        block). Measured with manipulation.yaml: with 0.1 m, 8 of the 96 runs 2-25 of seeds
        1-4 spent >= 50 % of their time in AVOID (up to 0.71, several minutes); with 0.25 m,
        none of the 48 runs 2-25 of seeds 1 and 3 (the worst two; at most 0.28).
    hues_deg : tuple of float, optional
        One per landmark, in the order of :func:`layout_names` (route order from the nest:
        the first group, the middle pair, then the other groups: N1-N3, M1, M2, F1-F3).
    hue_channel_deg : float
        Default hues (evenly spaced, ``(j + 1/2) 360 / L``) are moved to the nearest multiple
        of this, the centres of the adaptive layer's hue channels (15 deg: 24 channels;
        0 keeps them as they are) [DEFAULT]. With 8 landmarks the unsnapped hues 22.5, 67.5,
        ... deg lie exactly on channel boundaries, where the identity is either of two
        channels pass by pass (adaptive.yaml), so one landmark became two identities and
        each pass counted the other one as missing. Snapped: 30, 75, ..., 345 deg, still
        45 deg (3 channels) apart and never 0.
    seed, max_tries : ...
        As for arena A.
    """

    kind: Literal["C"] = "C"
    height: PositiveFloat = 1.2
    nest: Vec2 = (2.8, 0.6)
    feeder: Vec2 = (0.2, 0.6)
    obstacle_x: tuple[float, ...] = (0.8, 1.5, 2.2)
    obstacle_size: tuple[PositiveFloat, PositiveFloat] = (0.2, 0.45)
    first_obstacle_side: Literal["lower", "upper"] = "lower"
    middle_names: tuple[str, ...] = ("M1", "M2")
    middle_x: tuple[float, ...] = (1.4, 1.6)
    middle_offset: NonNegativeFloat = 0.18
    middle_side: Literal["auto", "lower", "upper"] = "auto"
    groups: tuple[LandmarkGroup, ...] = (
        LandmarkGroup(names=("N1", "N2", "N3"), x_range=(2.2, 2.6)),
        LandmarkGroup(names=("F1", "F2", "F3"), x_range=(0.4, 0.8)),
    )
    band: PositiveFloat = 0.5
    line_clearance: NonNegativeFloat = 0.12
    min_separation: NonNegativeFloat = 0.25
    min_goal_distance: NonNegativeFloat = 0.3
    obstacle_clearance: NonNegativeFloat = 0.25
    wall_clearance: NonNegativeFloat = 0.05
    hues_deg: tuple[float, ...] | None = None
    hue_channel_deg: NonNegativeFloat = 15.0
    seed: int | None = None
    max_tries: int = Field(default=100_000, ge=1)

    @model_validator(mode="after")
    def _check(self) -> ArenaCLayout:
        if len(self.middle_names) != len(self.middle_x):
            raise ValueError("middle_names and middle_x must have the same length")
        names = layout_names(self)
        _unique(names)
        check_hues(self.hues_deg, names, self.hue_channel_deg)
        return self


def _layout_tag(v: Any) -> str:
    # ``kind`` may be omitted: arena A is the default layout (docs/model.md §4.1)
    if isinstance(v, dict):
        return str(v.get("kind", "A"))
    return str(getattr(v, "kind", "A"))


LayoutParams = Annotated[
    Annotated[ArenaALayout, Tag("A")]
    | Annotated[ArenaCLayout, Tag("C")]
    | Annotated[ExplicitLayout, Tag("explicit")],
    Discriminator(_layout_tag),
]


def _unique(names: Sequence[str]) -> None:
    seen = set()
    for n in names:
        if n in seen:
            raise ValueError(f"landmark name '{n}' is used twice")
        seen.add(n)


def layout_names(p: ExplicitLayout | ArenaALayout | ArenaCLayout) -> list[str]:
    """Landmark names a layout will have, known without drawing anything."""
    if isinstance(p, ExplicitLayout):
        return [lm.name for lm in p.landmarks]
    if isinstance(p, ArenaALayout):
        return list(p.names)
    groups = [list(g.names) for g in p.groups]
    # order along the route from the nest: first group, middle pair, remaining groups
    return [*(groups[0] if groups else []), *p.middle_names, *[n for g in groups[1:] for n in g]]
