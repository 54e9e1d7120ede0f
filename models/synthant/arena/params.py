"""The parameters of ``synthant.arena`` (YAML ``params:``), validated apart from the module.

One class per parameter block (motor, proximity, camera, compass, odometry, odour, start) and
:class:`ArenaParams`, which holds them with the layout, the manipulations and the replay options
and checks the names and positions they refer to. The ports they size are documented in
:mod:`synthant.arena`.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, NonNegativeFloat, PositiveFloat, model_validator

from neurosim.plugin import Params

from ..layouts import ArenaALayout, LayoutParams, Manipulation, inside, layout_names
from ..world import PhysicsParams, RobotParams

Vec2 = tuple[float, float]


class MotorParams(Params):
    """Motor port scaling and motor noise (docs/model.md §1.1).

    Attributes
    ----------
    v_max : float
        Forward speed (m/s) at ``forward = 1``: the cruise speed v0 = 0.15.
    omega_max : float
        Turn rate (rad/s) at ``left = 1``: 2.0.
    speed_noise : float
        Relative s.d. of the speed per tick, ``v (1 + N(0, 0.05^2))``.
    omega_noise : float
        S.d. (rad/s) of the turn rate per tick, ``omega + N(0, 0.05^2)``.
    """

    v_max: PositiveFloat = 0.15
    omega_max: PositiveFloat = 2.0
    speed_noise: NonNegativeFloat = 0.05
    omega_noise: NonNegativeFloat = 0.05


class ProximityParams(Params):
    """Proximity ring.

    Attributes
    ----------
    angles_deg : tuple of float
        Egocentric ray angles (deg, counter-clockwise from ahead): 8 rays at 45 deg.
    range : float
        Range beyond the robot's rim (m), 0.10.
    """

    angles_deg: tuple[float, ...] = (0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0)
    range: PositiveFloat = 0.10


class CameraParams(Params):
    """Panoramic 1-D camera.

    Attributes
    ----------
    pixels : int
        Number of pixels, 180 (2 deg each over 360 deg).
    fov_deg : float
        Field of view (deg), centred on the heading; 360.
    max_range : float, optional
        Nothing beyond this distance (m) is seen; unlimited by default.
    hue_noise_deg : float
        S.d. of the hue noise (deg), one draw per landmark per tick (docs/model.md §5: 3 deg). The
        adaptive layer should not add hue noise again.
    colour_sectors : int
        Sectors of ``camera_colour`` across the field of view, 36 (10 deg each).
    colour_channels : int
        Hue channels of ``camera_colour``, 24 (15 deg of hue each).
    colour_kappa : float
        Von Mises concentration of the hue tuning, 100: a landmark's mass sits in 2-3
        adjacent channels (93.8 % + 2 x 3.1 % for a hue on a channel centre, 2 x 49.9 %
        between two; >= 96.9 % in the best pair of channels), so hues 36 deg (2.4 channels)
        apart, as in arena A, hardly overlap.
    """

    pixels: int = Field(default=180, ge=1)
    fov_deg: float = Field(default=360.0, gt=0.0, le=360.0)
    max_range: PositiveFloat | None = None
    hue_noise_deg: NonNegativeFloat = 3.0
    colour_sectors: int = Field(default=36, ge=1)
    colour_channels: int = Field(default=24, ge=1)
    colour_kappa: float = Field(default=100.0, ge=0.0, le=10_000.0)


class CompassParams(Params):
    """Compass.

    Attributes
    ----------
    cells : int
        Cells of the cosine code (8, as the HDA's N_h); also the size of ``odometry_code``.
    noise_deg : float
        S.d. of the heading noise (deg), 2.
    """

    cells: int = Field(default=8, ge=1)
    noise_deg: NonNegativeFloat = 2.0


class OdometryParams(Params):
    """Wheel odometry.

    Attributes
    ----------
    noise : float
        Relative s.d. of the measured step per tick (docs/model.md §1.1: "noise as above", 0.05).
    """

    noise: NonNegativeFloat = 0.05


class OdourParams(Params):
    """Odour field and sensors.

    Attributes
    ----------
    sigma : float
        Width (m) of ``C(x) = exp(-|x - x_f|^2 / (2 sigma^2))``: 0.25.
    noise : float
        Additive sensor noise s.d., 0.01.
    lateral : float
        Sensor offset to either side of the heading line (m), 0.03.
    forward : float
        Sensor offset ahead of the centre (m), 0.
    """

    sigma: PositiveFloat = 0.25
    noise: NonNegativeFloat = 0.01
    lateral: NonNegativeFloat = 0.03
    forward: float = 0.0


class StartParams(Params):
    """Start pose of every episode.

    Attributes
    ----------
    position : (float, float), optional
        Start centre; the nest centre by default (docs/model.md §1.1).
    heading_deg : float, optional
        Start heading (deg); by default drawn uniformly per episode from the episode's stream.

    In replay mode the track's first pose is the start instead.
    """

    position: Vec2 | None = None
    heading_deg: float | None = None


class EncounterParams(Params):
    """What counts as an encounter with a landmark (model.md §1.4), published for other modules.

    The arena does not use these itself: :meth:`synthant.arena.Arena.geometry` publishes them
    with the geometry, so the contextual module and the memory share one value.

    Attributes
    ----------
    radius : float
        Encounter radius r_det (m, centre to centre): 0.30.
    hysteresis : float
        A re-encounter counts only after the robot has left ``radius + hysteresis`` (m): 0.05.
    """

    radius: PositiveFloat = 0.30
    hysteresis: NonNegativeFloat = 0.05


class ArenaParams(Params):
    """Parameters of ``synthant.arena``.

    Attributes
    ----------
    arena : layout
        The arena layout (``kind: A`` by default, ``C`` or ``explicit``; see
        :mod:`synthant.layouts`).
    manipulations : list of Manipulation
        Per-episode landmark changes (see :mod:`synthant.layouts`).
    robot, physics, motor, proximity, camera, compass, odometry, odour, start, encounter : ...
        See the respective classes.
    end_on_goal : bool
        End the episode with ``"goal"`` at feeder contact (True).
    replay : str, optional
        Path of a track CSV (columns t, x, y, heading; relative to the current working
        directory, or absolute). If given the robot follows it and the motor port is ignored.
    replay_end : {"hold", "end"}
        At the end of the track, hold the last pose ("hold", the simulator's timeout ends the
        episode) or end the episode with outcome ``"track_end"``.
    """

    arena: LayoutParams = Field(default_factory=ArenaALayout)
    manipulations: tuple[Manipulation, ...] = ()
    robot: RobotParams = RobotParams()
    physics: PhysicsParams = PhysicsParams()
    motor: MotorParams = MotorParams()
    proximity: ProximityParams = ProximityParams()
    camera: CameraParams = CameraParams()
    compass: CompassParams = CompassParams()
    odometry: OdometryParams = OdometryParams()
    odour: OdourParams = OdourParams()
    start: StartParams = StartParams()
    encounter: EncounterParams = EncounterParams()
    end_on_goal: bool = True
    replay: str | None = None
    replay_end: Literal["hold", "end"] = "hold"

    @model_validator(mode="after")
    def _check(self) -> ArenaParams:
        names = set(layout_names(self.arena))
        w, h = self.arena.width, self.arena.height
        for k, m in enumerate(self.manipulations):
            unknown = [n for n in m.names() if n not in names]
            if unknown:
                raise ValueError(f"manipulations[{k}]: unknown landmark(s) {', '.join(unknown)}; "
                                 f"known: {', '.join(sorted(names))}")
            for n, (x, y) in m.move.items():
                if not inside(x, y, w, h):
                    raise ValueError(f"manipulations[{k}]: move {n} to ({x}, {y}) is outside "
                                     f"the {w} x {h} m arena")
        if self.start.position is not None:
            x, y = self.start.position
            if not inside(x, y, w, h):
                raise ValueError(f"start.position ({x}, {y}) is outside the arena")
        return self
