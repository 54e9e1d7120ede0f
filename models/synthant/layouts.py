"""Arena layouts (explicit, or generated from a seed) and per-episode landmark manipulations.

Three layout kinds, chosen by ``kind:`` (default ``A``):

``explicit``
    Everything given: arena size, nest, feeder, named landmarks with positions (and optionally
    hues), convex obstacle polygons.
``A``
    Spec §4.1 with the §10.2 correction: a 3 x 3 m arena, nest at (0.4, 0.5), feeder 2.5 m away
    at 35 deg; landmarks ``L1 .. L10`` placed uniformly at random *alongside* the nest -> feeder
    route (projection onto the route in [0, 1], at most ``band`` off the line), at least
    ``min_separation`` apart and ``min_goal_distance`` from nest and feeder (centre to centre).
``C``
    Spec §4.3 with the §10.2 correction: a 3 x 1.2 m corridor, nest right, feeder left, three
    wall-attached 0.2 x 0.45 m blocks alternating between the lower and upper wall that never cut
    the straight nest-feeder line; a fixed middle pair ``M1, M2`` 0.18 m off the line on the side
    away from the middle block; random groups near the nest (``N1..N3``) and near the feeder
    (``F1..F3``) within their x ranges.

Random placements use a generator passed in by the caller (the arena derives it from the system
seed, or from ``seed:`` to fix one arena across system seeds) and plain rejection sampling.

Manipulations are a list of entries applied at the start of an episode, in list order:

.. code-block:: yaml

    manipulations:
      - {run: 22, remove: [M1, M2]}            # run = episode index + 1 (the paper's numbering)
      - {run: 23, restore: [M1, M2]}           # back at their layout positions
      - {episode: 4, move: {L3: [1.2, 0.8]}}   # episode = 0-based index
      - {from_run: 11, displace: [L1, L2, L3], min_shift: 0.5, clearance: 0.2}

Within one entry the order is ``restore``, ``move``, ``remove``, ``displace``. Changes persist
until another entry changes them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Discriminator, Field, NonNegativeFloat, PositiveFloat, Tag, model_validator

from neurosim.types.base import Params

Vec2 = tuple[float, float]


# --------------------------------------------------------------------------- parameter models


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
    """Arena A of the landmark-stability experiment (``kind: A``, spec §4.1, §10.2).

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
        _check_hues(self.hues_deg, self.names, self.hue_channel_deg)
        return self


class ArenaCLayout(_ArenaBase):
    """Arena C of the manipulation/restoration task (``kind: C``, spec §4.3, §10.2).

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
        _check_hues(self.hues_deg, names, self.hue_channel_deg)
        return self


def _layout_tag(v: Any) -> str:
    # ``kind`` may be omitted: arena A is the default layout (spec §4.1)
    if isinstance(v, dict):
        return str(v.get("kind", "A"))
    return str(getattr(v, "kind", "A"))


LayoutParams = Annotated[
    Annotated[ArenaALayout, Tag("A")]
    | Annotated[ArenaCLayout, Tag("C")]
    | Annotated[ExplicitLayout, Tag("explicit")],
    Discriminator(_layout_tag),
]


class Manipulation(Params):
    """One manipulation entry (see the module docstring for the YAML form).

    Attributes
    ----------
    run, episode : int, optional
        Apply at one episode: ``run`` counts from 1 (run = episode + 1), ``episode`` from 0.
    from_run, from_episode : int, optional
        Apply at every episode from this one on (for ``displace``), ...
    until_run, until_episode : int, optional
        ... up to and including this one.
    restore : list of str
        Put these landmarks back at their layout positions (and make them present).
    move : dict of str to (float, float)
        Move these landmarks to the given centres (making them present).
    remove : list of str
        Take these landmarks out of the arena.
    displace : list of str
        Re-place these landmarks uniformly at random in the free area, at least ``min_shift``
        (centre distance, 0.5 m) from where they were and with at least ``clearance``
        (rim-to-surface gap, 0.2 m) to walls, obstacles, nest, feeder and the other landmarks;
        drawn from the episode's stream (same seed, same draws). Removed landmarks stay removed.
    max_tries : int
        Rejection-sampling attempts per landmark.
    """

    run: int | None = Field(default=None, ge=1)
    episode: int | None = Field(default=None, ge=0)
    from_run: int | None = Field(default=None, ge=1)
    from_episode: int | None = Field(default=None, ge=0)
    until_run: int | None = Field(default=None, ge=1)
    until_episode: int | None = Field(default=None, ge=0)
    restore: tuple[str, ...] = ()
    move: dict[str, Vec2] = Field(default_factory=dict)
    remove: tuple[str, ...] = ()
    displace: tuple[str, ...] = ()
    min_shift: NonNegativeFloat = 0.5
    clearance: NonNegativeFloat = 0.2
    max_tries: int = Field(default=10_000, ge=1)

    @model_validator(mode="after")
    def _check(self) -> Manipulation:
        starts = [k for k in ("run", "episode", "from_run", "from_episode")
                  if getattr(self, k) is not None]
        if len(starts) != 1:
            raise ValueError("give exactly one of run, episode, from_run, from_episode")
        ends = [k for k in ("until_run", "until_episode") if getattr(self, k) is not None]
        if ends and starts[0] in ("run", "episode"):
            raise ValueError("until_run/until_episode need from_run or from_episode")
        if len(ends) > 1:
            raise ValueError("give at most one of until_run, until_episode")
        if not (self.restore or self.move or self.remove or self.displace):
            raise ValueError("a manipulation needs restore, move, remove or displace")
        return self

    def names(self) -> list[str]:
        """All landmark names the entry refers to."""
        return [*self.restore, *self.move, *self.remove, *self.displace]

    def applies(self, episode: int) -> bool:
        """Whether the entry acts at the start of (0-based) ``episode``."""
        if self.run is not None:
            return episode == self.run - 1
        if self.episode is not None:
            return episode == self.episode
        first = self.from_episode if self.from_episode is not None else self.from_run - 1
        if episode < first:
            return False
        if self.until_episode is not None:
            return episode <= self.until_episode
        if self.until_run is not None:
            return episode <= self.until_run - 1
        return True


def _unique(names) -> None:
    seen = set()
    for n in names:
        if n in seen:
            raise ValueError(f"landmark name '{n}' is used twice")
        seen.add(n)


def _check_hues(hues, names, step_deg: float) -> None:
    """One hue per landmark if given; else the default hues must stay distinct when snapped."""
    if hues is not None:
        if len(hues) != len(names):
            raise ValueError(f"hues_deg has {len(hues)} entries for {len(names)} landmarks")
    elif len(np.unique(np.round(snapped_hues(len(names), step_deg), 9))) < len(names):
        raise ValueError(f"{len(names)} landmarks do not get distinct hues on a {step_deg} deg "
                         "grid; give hues_deg")


# --------------------------------------------------------------------------- resolved layout


@dataclass
class Layout:
    """A resolved arena: plain numbers, ready to build a world from.

    Attributes
    ----------
    width, height : float
        Interior ``[0, width] x [0, height]``.
    nest, feeder : numpy.ndarray
        ``(2,)`` centres, with ``nest_radius`` and ``feeder_radius``.
    names : list of str
        Landmark identities, in a fixed order (the row order of every landmark array).
    positions : numpy.ndarray
        ``(L, 2)`` layout (original) centres.
    radii : numpy.ndarray
        ``(L,)`` radii.
    hues : numpy.ndarray
        ``(L,)`` hues in radians, in [0, 2 pi).
    obstacles : list of numpy.ndarray
        Convex ``(V, 2)`` polygons.
    """

    width: float
    height: float
    nest: np.ndarray
    nest_radius: float
    feeder: np.ndarray
    feeder_radius: float
    names: list[str]
    positions: np.ndarray
    radii: np.ndarray
    hues: np.ndarray
    obstacles: list[np.ndarray] = field(default_factory=list)


def layout_names(p) -> list[str]:
    """Landmark names a layout will have, known without drawing anything."""
    if isinstance(p, ExplicitLayout):
        return [lm.name for lm in p.landmarks]
    if isinstance(p, ArenaALayout):
        return list(p.names)
    groups = [list(g.names) for g in p.groups]
    # order along the route from the nest: first group, middle pair, remaining groups
    return [*(groups[0] if groups else []), *p.middle_names, *[n for g in groups[1:] for n in g]]


def default_hues(n: int) -> np.ndarray:
    """Evenly spaced hues ``(j + 1/2) 2 pi / n``: distinct, and never exactly 0."""
    return (np.arange(n) + 0.5) * (2.0 * np.pi / max(n, 1))


def snapped_hues(n: int, step_deg: float) -> np.ndarray:
    """Default hues moved to the nearest multiple of ``step_deg`` (0: unchanged), in rad.

    Halves round up (``floor(x + 1/2)``), so the result does not depend on numpy's
    round-half-to-even; a hue that would land on 0 moves one step up (0 means "no landmark"
    in the camera's hue image).
    """
    h = default_hues(n)
    if step_deg <= 0:
        return h
    step = math.radians(step_deg)
    k = np.floor(h / step + 0.5)
    k = np.where(np.mod(k * step, 2.0 * np.pi) < 1e-12, k + 1, k)
    return np.mod(k * step, 2.0 * np.pi)


def _hues(hues_deg, n: int, step_deg: float = 0.0) -> np.ndarray:
    if hues_deg is None:
        return snapped_hues(n, step_deg)
    return np.mod(np.deg2rad(np.asarray(hues_deg, dtype=float)), 2.0 * np.pi)


def build_layout(p, rng: np.random.Generator) -> Layout:
    """Resolve layout parameters into a :class:`Layout`, drawing placements from ``rng``."""
    if isinstance(p, ExplicitLayout):
        return explicit_layout(p)
    if isinstance(p, ArenaALayout):
        return arena_a(p, rng)
    return arena_c(p, rng)


def explicit_layout(p: ExplicitLayout) -> Layout:
    """Return the layout exactly as written."""
    n = len(p.landmarks)
    default = default_hues(n)
    hues = np.array([default[j] if lm.hue_deg is None else math.radians(lm.hue_deg)
                     for j, lm in enumerate(p.landmarks)])
    return Layout(
        width=p.width, height=p.height,
        nest=np.array(p.nest, dtype=float), nest_radius=p.nest_radius,
        feeder=np.array(p.feeder, dtype=float), feeder_radius=p.feeder_radius,
        names=[lm.name for lm in p.landmarks],
        positions=np.array([lm.position for lm in p.landmarks], dtype=float).reshape(n, 2),
        radii=np.full(n, p.landmark_radius),
        hues=np.mod(hues, 2.0 * np.pi),
        obstacles=[np.array(poly, dtype=float) for poly in p.obstacles],
    )


def _spaced(q, placed, p, lo: float, nest, feeder) -> bool:
    """Check the placement rule arenas A and C share.

    ``q`` lies at least ``lo`` inside the walls, ``p.min_goal_distance`` from nest and feeder
    and ``p.min_separation`` from every point of ``placed`` (centre distances).
    """
    if not inside(q[0], q[1], p.width, p.height, lo):
        return False
    if min(_dist(q, nest), _dist(q, feeder)) < p.min_goal_distance:
        return False
    return all(_dist(q, o) >= p.min_separation for o in placed)


def _place(sample, ok, max_tries: int, what: str) -> np.ndarray:
    for _ in range(max_tries):
        q = sample()
        if ok(q):
            return q
    raise RuntimeError(f"could not place {what} in {max_tries} tries; relax the constraints")


def _place_all(names, sample, ok, fixed, max_tries: int) -> list[np.ndarray]:
    """Place one point per name by rejection sampling, ``ok(q, placed)`` deciding.

    Sequential placement can paint itself into a corner (the first points taking the room the
    last one needs), so a failed round restarts the whole sequence; ``max_tries`` bounds the
    total number of draws.
    """
    per_item = min(max_tries, 2000)
    for _ in range(max(1, max_tries // per_item)):
        placed: list[np.ndarray] = []
        for _ in names:
            for _ in range(per_item):
                q = sample()
                if ok(q, fixed + placed):
                    placed.append(q)
                    break
            else:
                break
        if len(placed) == len(names):
            return placed
    raise RuntimeError(f"could not place landmarks {', '.join(names)} in {max_tries} draws; "
                       "relax the constraints")


def arena_a(p: ArenaALayout, rng: np.random.Generator) -> Layout:
    """Arena A: landmarks alongside the nest -> feeder route (spec §4.1 + §10.2)."""
    nest = np.array(p.nest, dtype=float)
    a = math.radians(p.feeder_angle_deg)
    u = np.array([math.cos(a), math.sin(a)])
    n_hat = np.array([-u[1], u[0]])
    feeder = nest + p.feeder_distance * u
    R = p.landmark_radius
    lo = R + p.wall_clearance

    def sample():
        return nest + rng.uniform(0.0, p.feeder_distance) * u + rng.uniform(-p.band, p.band) * n_hat

    def ok(q, placed):
        return _spaced(q, placed, p, lo, nest, feeder)

    placed = _place_all(p.names, sample, ok, [], p.max_tries)
    n = len(p.names)
    return Layout(
        width=p.width, height=p.height, nest=nest, nest_radius=p.nest_radius,
        feeder=feeder, feeder_radius=p.feeder_radius, names=list(p.names),
        positions=np.array(placed, dtype=float).reshape(n, 2), radii=np.full(n, R),
        hues=_hues(p.hues_deg, n, p.hue_channel_deg), obstacles=[],
    )


def arena_c_obstacles(p: ArenaCLayout) -> tuple[list[np.ndarray], list[str]]:
    """Return the wall-attached blocks of arena C and the wall (lower/upper) of each."""
    w, depth = p.obstacle_size
    polys, sides = [], []
    side = p.first_obstacle_side
    for x in p.obstacle_x:
        y0, y1 = (0.0, depth) if side == "lower" else (p.height - depth, p.height)
        polys.append(np.array([[x - w / 2, y0], [x + w / 2, y0], [x + w / 2, y1], [x - w / 2, y1]]))
        sides.append(side)
        side = "upper" if side == "lower" else "lower"
    return polys, sides


def arena_c(p: ArenaCLayout, rng: np.random.Generator) -> Layout:
    """Arena C: wall-attached blocks, a fixed middle pair and random end groups (§4.3, §10.2)."""
    nest = np.array(p.nest, dtype=float)
    feeder = np.array(p.feeder, dtype=float)
    R = p.landmark_radius
    obstacles, sides = arena_c_obstacles(p)
    route = feeder - nest
    u = route / np.linalg.norm(route)
    n_hat = np.array([-u[1], u[0]])
    if n_hat[1] < 0:
        n_hat = -n_hat  # +n_hat points to the upper wall

    def line_point(x):
        # the point of the nest-feeder line at abscissa x (the line is not vertical in arena C)
        s = (x - nest[0]) / u[0] if abs(u[0]) > 1e-12 else 0.0
        return nest + s * u

    mid = {}
    if p.middle_names:
        side = p.middle_side
        if side == "auto" and obstacles:
            xm = float(np.mean(p.middle_x))
            k = int(np.argmin([abs(x - xm) for x in p.obstacle_x]))
            side = "lower" if sides[k] == "upper" else "upper"
        sign = 1.0 if side == "upper" else -1.0
        for name, x in zip(p.middle_names, p.middle_x, strict=True):
            mid[name] = line_point(x) + sign * p.middle_offset * n_hat

    placed: list[np.ndarray] = list(mid.values())
    lo = R + p.wall_clearance
    positions: dict[str, np.ndarray] = dict(mid)
    for g in p.groups:
        x0, x1 = g.x_range

        def sample(x0=x0, x1=x1):
            x = rng.uniform(x0, x1)
            return line_point(x) + rng.uniform(-p.band, p.band) * n_hat

        def ok(q, placed):
            off = abs(float((q - nest) @ n_hat))
            if off < p.line_clearance or off > p.band:
                return False
            if any(point_polygon_distance(q, o) - R < p.obstacle_clearance for o in obstacles):
                return False
            return _spaced(q, placed, p, lo, nest, feeder)

        group = _place_all(g.names, sample, ok, placed, p.max_tries)
        placed += group
        positions.update(zip(g.names, group, strict=True))
    names = layout_names(p)
    n = len(names)
    return Layout(
        width=p.width, height=p.height, nest=nest, nest_radius=p.nest_radius,
        feeder=feeder, feeder_radius=p.feeder_radius, names=names,
        positions=np.array([positions[k] for k in names], dtype=float).reshape(n, 2),
        radii=np.full(n, R), hues=_hues(p.hues_deg, n, p.hue_channel_deg),
        obstacles=obstacles,
    )


# --------------------------------------------------------------------------- geometry helpers


def _dist(p, q) -> float:
    return math.hypot(p[0] - q[0], p[1] - q[1])


def inside(x: float, y: float, width: float, height: float, margin: float = 0.0) -> bool:
    """Whether ``(x, y)`` lies in ``[margin, width - margin] x [margin, height - margin]``."""
    return margin <= x <= width - margin and margin <= y <= height - margin


def is_convex(poly: np.ndarray) -> bool:
    """Whether the vertices form a non-degenerate convex polygon (either orientation)."""
    v = np.asarray(poly, dtype=float)
    e = np.roll(v, -1, axis=0) - v
    cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    nz = cross[np.abs(cross) > 1e-12]
    return len(nz) >= 3 and (bool(np.all(nz > 0)) or bool(np.all(nz < 0)))


def point_segment_distance(p, a, b) -> float:
    """Euclidean distance from point ``p`` to segment ``a b``."""
    p, a, b = (np.asarray(z, dtype=float) for z in (p, a, b))
    e = b - a
    ee = float(e @ e)
    t = 0.0 if ee == 0.0 else min(1.0, max(0.0, float((p - a) @ e) / ee))
    return float(np.hypot(*(p - a - t * e)))


def point_in_polygon(p, poly) -> bool:
    """Even-odd test: whether ``p`` lies inside the polygon."""
    x, y = float(p[0]), float(p[1])
    odd = False
    v = np.asarray(poly, dtype=float)
    for (x1, y1), (x2, y2) in zip(v, np.roll(v, -1, axis=0), strict=True):
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            odd = not odd
    return odd


def point_polygon_distance(p, poly) -> float:
    """Distance from ``p`` to a polygon (0 inside it)."""
    if point_in_polygon(p, poly):
        return 0.0
    v = np.asarray(poly, dtype=float)
    w = np.roll(v, -1, axis=0)
    return min(point_segment_distance(p, a, b) for a, b in zip(v, w, strict=True))


def clearance_gap(layout: Layout, q, radius: float, others: np.ndarray,
                  other_radii: np.ndarray) -> float:
    """Smallest rim-to-surface gap of a disc ``(q, radius)`` to everything in the arena.

    Walls, obstacles, the nest and feeder discs and the discs ``others`` ``(K, 2)`` with
    ``other_radii`` all count; a negative value means overlap.
    """
    x, y = float(q[0]), float(q[1])
    gaps = [x - radius, layout.width - x - radius, y - radius, layout.height - y - radius,
            _dist(q, layout.nest) - radius - layout.nest_radius,
            _dist(q, layout.feeder) - radius - layout.feeder_radius]
    gaps += [point_polygon_distance(q, o) - radius for o in layout.obstacles]
    if len(others):
        d = np.hypot(others[:, 0] - x, others[:, 1] - y) - other_radii - radius
        gaps.append(float(d.min()))
    return min(gaps)


# --------------------------------------------------------------------------- manipulations


@dataclass
class LandmarkState:
    """Where the landmarks are now; carried from episode to episode.

    Attributes
    ----------
    positions : numpy.ndarray
        ``(L, 2)`` current centres (kept while a landmark is removed, for ``displace``).
    present : numpy.ndarray
        ``(L,)`` bool: whether each landmark is in the arena.
    """

    positions: np.ndarray
    present: np.ndarray

    @classmethod
    def from_layout(cls, layout: Layout) -> LandmarkState:
        """All landmarks present at their layout positions."""
        return cls(layout.positions.copy(), np.ones(len(layout.names), dtype=bool))

    def observed(self) -> np.ndarray:
        """``(L, 2)`` positions with NaN rows for removed landmarks (the trace row)."""
        out = self.positions.copy()
        out[~self.present] = np.nan
        return out


def _pos(p) -> list[float] | None:
    return None if p is None else [float(p[0]), float(p[1])]


def apply_manipulations(
    manipulations, episode: int, layout: Layout, state: LandmarkState,
    rng: np.random.Generator,
) -> list[dict]:
    """Apply every entry that acts at ``episode`` to ``state`` (in place).

    Parameters
    ----------
    manipulations : sequence of Manipulation
        The entries, applied in list order.
    episode : int
        0-based episode index.
    layout : Layout
        The arena (layout positions for ``restore``, geometry for ``displace``).
    state : LandmarkState
        Modified in place.
    rng : numpy.random.Generator
        The episode's stream for ``displace``.

    Returns
    -------
    list of dict
        One event payload per change: ``landmark``, ``action`` (restore, move, remove,
        displace), ``previous`` and ``position`` (``[x, y]`` or None when absent).
    """
    index = {n: j for j, n in enumerate(layout.names)}
    events: list[dict] = []

    def change(name, action, present, position=None):
        # set landmark ``name`` (to ``position``, if given) and record the event
        j = index[name]
        was, before = bool(state.present[j]), state.positions[j].copy()
        if position is not None:
            state.positions[j] = position
        state.present[j] = present
        events.append({
            "landmark": name, "action": action,
            "previous": _pos(before) if was else None,
            "position": _pos(state.positions[j]) if present else None,
        })

    for m in manipulations:
        if not m.applies(episode):
            continue
        for name in m.restore:
            change(name, "restore", True, layout.positions[index[name]])
        for name, xy in m.move.items():
            change(name, "move", True, xy)
        for name in m.remove:
            change(name, "remove", False)
        for name in m.displace:
            j = index[name]
            if state.present[j]:  # removed landmarks stay removed
                change(name, "displace", True, displace_one(
                    layout, state, j, m.min_shift, m.clearance, rng, m.max_tries))
    return events


def displace_one(layout: Layout, state: LandmarkState, j: int, min_shift: float,
                 clearance: float, rng: np.random.Generator, max_tries: int) -> np.ndarray:
    """Draw a new centre for landmark ``j``: uniform over the arena, rejection-sampled.

    The new centre is at least ``min_shift`` from the current one and its rim keeps at least
    ``clearance`` from walls, obstacles, nest, feeder and the other present landmarks.
    """
    r = float(layout.radii[j])
    old = state.positions[j].copy()
    others = np.array([k for k in range(len(layout.names)) if k != j and state.present[k]],
                      dtype=int)
    op, orad = state.positions[others], layout.radii[others]
    lo = r + clearance

    def sample():
        return np.array([rng.uniform(lo, layout.width - lo), rng.uniform(lo, layout.height - lo)])

    def ok(q):
        return _dist(q, old) >= min_shift and clearance_gap(layout, q, r, op, orad) >= clearance

    return _place(sample, ok, max_tries, f"landmark {layout.names[j]}")
