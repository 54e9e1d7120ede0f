"""``synthant.arena``: the SyntheticAnt's body and world as a neurosim module.

A differential-drive robot in a pymunk arena (:mod:`synthant.world`) with walls, named
landmarks that can be moved and removed between episodes, fixed obstacles, a nest and a feeder
with an odour field. Each tick (``step``) the module reads the motor group, drives the robot for
``dt`` with ``physics.substeps`` physics steps, senses (:mod:`synthant.sensors`) and writes its
output ports, which reach their groups as excitatory input on the next tick. Feeder contact ends
the episode with outcome ``"goal"``; timeouts are the simulator's.

Ports
-----
All sizes come from the parameters; defaults in brackets. Every port is a flat float64 array.

==================  =============  ===========================================================
port                size           encoding
==================  =============  ===========================================================
``motor`` (input)   4              ``[forward, backward, left, right]`` rates, each clipped to
                                   [0, 1]: ``v = v_max (forward - backward)`` (m/s) and
                                   ``omega = omega_max (left - right)`` (rad/s, + is
                                   counter-clockwise), then motor noise ``v (1 + N(0, s_v^2))``,
                                   ``omega + N(0, s_w^2)``. Non-negative rates can drive and
                                   steer both ways. A command acts after one physics substep
                                   (``dt / substeps``, the motor latency).
``proximity``       n rays [8]     ``1 - d/range`` in [0, 1], 0 when nothing is within
                                   ``range`` [0.10 m]; ``d`` from the robot's rim. Ray k looks at
                                   egocentric ``angles_deg[k]`` [0, 45, ..., 315]: 0 ahead, 2
                                   left, 4 behind, 6 right. Walls, obstacles and landmarks.
``camera_landmark`` pixels [180]   1 where a landmark is the nearest surface along the pixel's
                                   centre ray, else 0 (occlusion by landmarks and obstacles).
                                   Pixel i looks at egocentric ``-fov/2 + (i + 1/2) fov/P``
                                   (counter-clockwise; 2 deg/pixel; 89|90 straddle ahead).
``camera_hue``      pixels         that landmark's hue as a fraction of a turn, in [0, 1)
                                   (``hue / 2 pi``, plus ``hue_noise_deg`` [3 deg] per landmark
                                   per tick), 0 elsewhere. Default hues are never 0.
``camera_occupancy`` pixels        1 where a landmark or an obstacle is seen, 0 for the wall
                                   background.
``camera_colour``   sectors x      retinotopic colour map, row-major ``[channels, sectors]``
                    channels       (index ``k * sectors + s``): cell ``(s, k)`` = sum over
                    [36 x 24]      the landmark pixels p of sector s of ``c_k(h_p)``, a von
                                   Mises hue tuning centred at ``k / channels`` turns
                                   (``colour_kappa`` [100]) normalised over k, so each landmark
                                   pixel adds exactly 1. Sector s holds pixels
                                   ``floor((i + 1/2) S / P) = s`` (10 deg; 17|18 straddle
                                   ahead); channels are 15 deg of hue. 0 when nothing is seen.
``compass``         cells [8]      ``(1 + cos(theta_c - 2 pi j / N)) / 2`` in [0, 1], with
                                   ``theta_c = theta + N(0, noise^2)`` [2 deg]; decodes by the
                                   population vector.
``odometry``        2              ``[ds, theta_c]``: measured step this tick (m; displacement
                                   projected on the mid-tick heading, times
                                   ``1 + N(0, odometry.noise^2)``; negative when reversing) and
                                   the same compass heading as ``compass`` (rad, [0, 2 pi)).
``odometry_code``   cells          ``ds (1 + cos(theta_c - 2 pi j / N)) / 2`` (m): summed over
                                   ticks it is a non-negative HDA population (spec §1.3); decode
                                   from ``a_j - mean(a)``.
``odour``           2              ``[left, right]`` odour ``C + N(0, noise^2)`` clipped at 0,
                                   sensors ``lateral`` [0.03 m] left/right of the centre.
``contact``         2              ``[nest, feeder]``: 1 while the robot's disc touches that
                                   disc, else 0.
==================  =============  ===========================================================

Recorded: ``pose`` = ``[x, y, heading]`` (m, m, rad in (-pi, pi]) every recorded tick; per
episode ``landmarks`` ``(L, 2)`` (NaN rows for removed landmarks). Events: ``manipulation``
(per changed landmark, at episode start) and ``goal`` (at feeder contact).

Parameters (YAML ``params:``; every key optional, defaults from spec §1.1, §5 and §10)::

    arena:                        # layout, see synthant.layouts: kind A (default), C or explicit
      kind: C
      seed: 7                     # optional: fix the placement across system seeds
    manipulations:                # see synthant.layouts
      - {run: 22, remove: [M1, M2]}
      - {run: 23, restore: [M1, M2]}
    robot: {radius: 0.035, mass: 0.2}
    physics: {substeps: 4, iterations: 10, max_force: 10.0, max_torque: 1.0, friction: 0.0,
              collision_slop: 1.0e-4, wall_thickness: 0.5}
    motor: {v_max: 0.15, omega_max: 2.0, speed_noise: 0.05, omega_noise: 0.05}
    proximity: {angles_deg: [0, 45, 90, 135, 180, 225, 270, 315], range: 0.10}
    camera: {pixels: 180, fov_deg: 360, max_range: null, hue_noise_deg: 3.0,
             colour_sectors: 36, colour_channels: 24, colour_kappa: 100.0}
    compass: {cells: 8, noise_deg: 2.0}
    odometry: {noise: 0.05}
    odour: {sigma: 0.25, noise: 0.01, lateral: 0.03, forward: 0.0}
    start: {position: null, heading_deg: null}   # nest centre, heading drawn per episode
    end_on_goal: true
    replay: null                  # or path/to/track.csv (relative to the working directory)
    replay_end: hold              # or "end": end the episode with "track_end"

Random streams: per-tick noise comes from ``ctx.rng`` (drawn in blocks). Layout placements
and each episode's displacements and start heading come from streams *derived* from the seed
sequence of ``ctx.rng`` (keyed by purpose and episode index), so they depend only on the
system seed and the episode index, not on how long earlier episodes ran.
"""

from __future__ import annotations

import json
import math
import pickle
from typing import Any, Literal

import numpy as np
from pydantic import Field, NonNegativeFloat, PositiveFloat, model_validator

from neurosim.modules import Module, ModuleContext, Port
from neurosim.types.base import Params
from neurosim.types.registry import MODULES

from . import sensors as S
from .layouts import (
    ArenaALayout,
    LandmarkState,
    LayoutParams,
    Manipulation,
    apply_manipulations,
    build_layout,
    inside,
    layout_names,
)
from .replay import load_track
from .world import PhysicsParams, RobotParams, World

Vec2 = tuple[float, float]

#: constant mixed into the derived seed sequences so they cannot collide with the simulator's
#: own spawned children (which use small integer spawn keys)
_STREAM_TAG = 0x5A4E7
_LAYOUT, _MANIPULATION, _HEADING = 0, 1, 2
_NOISE_BLOCK = 256  # ticks of noise drawn per Generator call: one call costs as much as a tick


class MotorParams(Params):
    """Motor port scaling and motor noise (spec §1.1).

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
        S.d. of the hue noise (deg), one draw per landmark per tick (spec §5: 3 deg). The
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
        Relative s.d. of the measured step per tick (spec §1.1: "noise as above", 0.05).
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
        Start centre; the nest centre by default (spec §1.1).
    heading_deg : float, optional
        Start heading (deg); by default drawn uniformly per episode from the episode's stream.

    In replay mode the track's first pose is the start instead.
    """

    position: Vec2 | None = None
    heading_deg: float | None = None


class ArenaParams(Params):
    """Parameters of ``synthant.arena``.

    Attributes
    ----------
    arena : layout
        The arena layout (``kind: A`` by default, ``C`` or ``explicit``; see
        :mod:`synthant.layouts`).
    manipulations : list of Manipulation
        Per-episode landmark changes (see :mod:`synthant.layouts`).
    robot, physics, motor, proximity, camera, compass, odometry, odour, start : ...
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


def _base_seed_sequence(rng: np.random.Generator) -> np.random.SeedSequence:
    ss = getattr(rng.bit_generator, "seed_seq", None)
    if isinstance(ss, np.random.SeedSequence):
        return ss
    # a generator without a seed sequence (restored from raw state): one draw fixes the base
    return np.random.SeedSequence(int(rng.integers(2**63)))


@MODULES.register("synthant.arena")
class Arena(Module):
    """The SyntheticAnt's robot, arena and sensors (see the module docstring for the ports).

    Parameters
    ----------
    params : ArenaParams
        Validated parameters.
    ctx : ModuleContext
        ``dt``, ``rng`` and the episode/event hooks.
    """

    Params = ArenaParams

    def __init__(self, params: ArenaParams, ctx: ModuleContext):
        super().__init__(params, ctx)
        p = params
        self._seed_seq = _base_seed_sequence(ctx.rng)
        seed = getattr(p.arena, "seed", None)
        layout_rng = (np.random.default_rng(seed) if seed is not None
                      else self._stream(_LAYOUT))
        self.layout = build_layout(p.arena, layout_rng)
        self.landmarks = LandmarkState.from_layout(self.layout)
        self.track = load_track(p.replay).resample(ctx.dt) if p.replay else None

        n_rays = len(p.proximity.angles_deg)
        n_pix = p.camera.pixels
        n_c = p.compass.cells
        self.inputs = {"motor": Port(4, "[forward, backward, left, right] in [0, 1]")}
        self.outputs = {
            "proximity": Port(n_rays, "1 - d/range per ray, 0 = nothing in range"),
            "camera_landmark": Port(n_pix, "1 where a landmark is seen"),
            "camera_hue": Port(n_pix, "landmark hue / 2 pi, 0 elsewhere"),
            "camera_occupancy": Port(n_pix, "1 where a landmark or obstacle is seen"),
            "camera_colour": Port(p.camera.colour_sectors * p.camera.colour_channels,
                                  "[channels, sectors] hue tuning summed over landmark pixels"),
            "compass": Port(n_c, "(1 + cos(theta_c - phi_j)) / 2"),
            "odometry": Port(2, "[step length m, compass heading rad in [0, 2 pi)]"),
            "odometry_code": Port(n_c, "step * (1 + cos(theta_c - phi_j)) / 2"),
            "odour": Port(2, "[left, right] odour concentration"),
            "contact": Port(2, "[nest, feeder] contact"),
        }
        self._ports = {name: np.zeros(port.size) for name, port in self.outputs.items()}
        self._last_outputs: Any = None

        # sensing geometry that never changes: egocentric ray sets (camera pixels first, then
        # the proximity rays, so one pass serves both) and the obstacle edges
        fov = math.radians(p.camera.fov_deg)
        rays = np.concatenate([S.pixel_angles(n_pix, fov), np.deg2rad(p.proximity.angles_deg)])
        self._dirs_local = S.unit_vectors(rays)
        self._n_pix = n_pix
        cam = p.camera
        self._colour = (S.pixel_sectors(n_pix, cam.colour_sectors), cam.colour_sectors,
                        cam.colour_channels, cam.colour_kappa)
        oa, ob, _ = S.polygon_edges(self.layout.obstacles)
        self._obstacle_edges = S.Segments(oa, ob)
        self._n_obstacle_edges = len(oa)
        self._no_obstacles = np.zeros((0, len(rays)))
        self._far = np.full(n_rays, np.inf)
        self._preferred = S.compass_preferred(n_c)
        self._max_range = math.inf if p.camera.max_range is None else p.camera.max_range
        self._hue_sd_turns = p.camera.hue_noise_deg / 360.0
        self._nest = (float(self.layout.nest[0]), float(self.layout.nest[1]))
        self._feeder = (float(self.layout.feeder[0]), float(self.layout.feeder[1]))
        r = p.robot.radius
        # a landmark matters to a proximity ray only if its chord midpoint (>= its surface)
        # lies within the rim + range + its radius
        reach = r + p.proximity.range + float(self.layout.radii.max(initial=0.0))
        # constants of the tick loop, unpacked once per tick (cheaper than attribute chains)
        self._consts = (r, p.proximity.range, reach, math.radians(p.compass.noise_deg),
                        p.odometry.noise, p.odour.lateral, p.odour.forward, p.odour.sigma,
                        p.odour.noise, self.layout.width, self.layout.height,
                        self.layout.nest_radius, self.layout.feeder_radius)

        # noise columns: speed, omega, compass, odometry, odour L, odour R, hue per landmark
        self._noise_cols = 6 + len(self.layout.names)
        self._noise = np.zeros((0, self._noise_cols))
        self._noise_i = 0

        self.pose = np.zeros(3)
        self._tick_in_episode = 0
        self._goal = False
        self._track_ended = False
        self._start_world(0, draw_heading=False)

    # ------------------------------------------------------------------ streams and set-up

    def _stream(self, *key: int) -> np.random.Generator:
        """Return a generator derived from the system seed and ``key`` (purpose, episode...)."""
        ss = self._seed_seq
        child = np.random.SeedSequence(ss.entropy,
                                       spawn_key=(*ss.spawn_key, _STREAM_TAG, *key))
        return np.random.default_rng(child)

    def _noise_row(self) -> np.ndarray:
        if self._noise_i >= len(self._noise):
            self._noise = self.ctx.rng.standard_normal((_NOISE_BLOCK, self._noise_cols))
            self._noise_i = 0
        row = self._noise[self._noise_i]
        self._noise_i += 1
        return row

    def _start_world(self, index: int, draw_heading: bool = True) -> None:
        """Rebuild the space with the current landmarks and put the robot at the start."""
        lm, lay = self.landmarks, self.layout
        self.world = World(lay, lm.positions, lm.present, self.params.robot, self.params.physics)
        present = np.flatnonzero(lm.present)
        self._centres = lm.positions[present].copy()
        self._radii = lay.radii[present].copy()
        self._hue_turns = lay.hues[present] / S.TWO_PI
        # noise columns of the present landmarks' hues (a slice, i.e. a view, if all are)
        n = len(lay.names)
        self._hue_cols = slice(6, 6 + n) if len(present) == n else 6 + present
        if self.track is not None:
            x, y, th = (float(v) for v in self.track[0])
        else:
            st = self.params.start
            x, y = st.position if st.position is not None else self._nest
            if st.heading_deg is not None:
                th = math.radians(st.heading_deg)
            elif draw_heading:
                th = float(self._stream(_HEADING, index).uniform(-math.pi, math.pi))
            else:
                th = 0.0
        self.world.set_pose(x, y, th)
        self._last = (x, y, th)
        self.pose[:] = (x, y, S.wrap_angle(th))

    # ------------------------------------------------------------------ Module interface

    def init(self, outputs: dict[str, np.ndarray]) -> None:
        """Bind the simulator's output arrays and write the sensors of the current pose."""
        self._bind(outputs)
        self._sense(*self._last, *self._last)

    def _bind(self, outputs: dict[str, np.ndarray]) -> None:
        # write straight into the simulator's arrays (no copy per tick); keep our own buffer
        # for a port the simulator does not pass
        for name, arr in outputs.items():
            if name in self._ports and arr is not self._ports[name]:
                flat = arr.reshape(-1)
                if flat.size != self.outputs[name].size or not np.shares_memory(flat, arr):
                    raise ValueError(f"output '{name}' needs a contiguous array of "
                                     f"{self.outputs[name].size} cells")
                flat[:] = self._ports[name]
                self._ports[name] = flat
        self._last_outputs = outputs

    def on_episode_start(self, index: int) -> None:
        """Apply the episode's manipulations, rebuild the world, put the robot at the start."""
        events = apply_manipulations(self.params.manipulations, index, self.layout,
                                     self.landmarks, self._stream(_MANIPULATION, index))
        for e in events:
            self.ctx.emit("manipulation", **e)
        self._start_world(index)
        self._tick_in_episode = 0
        self._goal = False
        self._track_ended = False
        self._sense(*self._last, *self._last)

    def on_episode_end(self, index: int, outcome: str) -> dict[str, np.ndarray]:
        """Return the landmark positions of the episode (NaN rows for removed ones)."""
        return {"landmarks": self.landmarks.observed()}

    def episode_recordables(self) -> dict[str, tuple[int, ...]]:
        """One ``(L, 2)`` row of landmark positions per episode."""
        return {"landmarks": (len(self.layout.names), 2)}

    def recordables(self) -> dict[str, np.ndarray]:
        """``pose``: ``[x, y, heading]`` of the robot, updated in place every step."""
        return {"pose": self.pose}

    def trace_attrs(self) -> dict[str, Any]:
        """Arena geometry for plots: size, nest, feeder, landmarks, obstacles."""
        lay = self.layout
        return {
            "size": [lay.width, lay.height],
            "nest": [float(v) for v in lay.nest],
            "nest_radius": lay.nest_radius,
            "feeder": [float(v) for v in lay.feeder],
            "feeder_radius": lay.feeder_radius,
            "landmark_ids": list(lay.names),
            "landmark_positions": lay.positions.tolist(),
            "landmark_radius": lay.radii.tolist(),
            "landmark_hue_deg": np.rad2deg(lay.hues).tolist(),
            "obstacles": json.dumps([o.tolist() for o in lay.obstacles]),
            "robot_radius": self.params.robot.radius,
        }

    def dataset_attrs(self) -> dict[str, dict[str, Any]]:
        """Name the rows of the per-episode ``landmarks`` dataset (normative attr)."""
        return {"landmarks": {"landmark_ids": list(self.layout.names)}}

    def step(self, inputs: dict[str, np.ndarray], outputs: dict[str, np.ndarray]) -> None:
        """Drive one tick (or follow the replay track), sense, and check for the feeder."""
        if outputs is not self._last_outputs:
            self._bind(outputs)
        noise = self._noise_row()
        before = self._last
        if self.track is None:
            self._move(inputs.get("motor"), noise)
        else:
            self._follow()
        self._tick_in_episode += 1
        self._sense(*before, *self._last, noise)
        if self._ports["contact"][1] > 0.0 and not self._goal:
            self._goal = True
            x, y = self._last[0], self._last[1]
            self.ctx.emit("goal", x=x, y=y, t=self._tick_in_episode * self.ctx.dt)
            if self.params.end_on_goal:
                self.ctx.end_episode("goal")

    # ------------------------------------------------------------------ tick phases

    def _move(self, motor, noise) -> None:
        """Turn the motor rates into a noisy (v, omega) and run the physics for one tick."""
        p = self.params.motor
        if motor is None:
            v = w = 0.0
        else:
            f, b, left, right = (min(1.0, max(0.0, u)) for u in motor.tolist())
            v = p.v_max * (f - b)
            w = p.omega_max * (left - right)
        v *= 1.0 + p.speed_noise * float(noise[0])
        w += p.omega_noise * float(noise[1])
        self.world.drive(v, w, self.ctx.dt)
        self._last = self.world.pose()

    def _follow(self) -> None:
        """Replay: put the robot at the track's pose for the end of this tick."""
        k = self._tick_in_episode + 1
        last = len(self.track) - 1
        if k >= last:
            k = last
            if self.params.replay_end == "end" and not self._track_ended:
                self._track_ended = True
                self.ctx.end_episode("track_end")
        x, y, th = (float(v) for v in self.track[k])
        self.world.set_pose(x, y, th)
        self._last = (x, y, th)

    def _sense(self, x0: float, y0: float, th0: float, x: float, y: float, th: float,
               noise: np.ndarray | None = None) -> None:
        """Compute every output port at pose ``(x, y, th)`` after a move from ``(x0, y0, th0)``."""
        if noise is None:
            noise = self._noise_row()
        (r, prox_range, reach, compass_sd, odo_sd, lateral, forward, sigma, odour_sd, W, H,
         nest_r, feeder_r) = self._consts
        ports = self._ports
        pose = self.pose
        pose[0] = x
        pose[1] = y
        pose[2] = S.wrap_angle(th)
        _, _, n_compass, n_odo, n_left, n_right = noise[:6].tolist()

        # one analytic pass over landmarks and obstacle edges for pixels + proximity rays
        P = self._n_pix
        dirs = S.world_directions(self._dirs_local, th)
        key = S.ray_circle_key(x, y, dirs, self._centres, self._radii)
        t_ob = (S.ray_segment_depth(x, y, dirs, self._obstacle_edges)
                if self._n_obstacle_edges else self._no_obstacles)
        # hues in turns (fractions of 2 pi), noise added in the same unit
        hue = self._hue_turns + self._hue_sd_turns * noise[self._hue_cols]
        hue %= 1.0
        S.camera_image(key[:, :P], t_ob[:, :P], hue, self._max_range,
                       out=(ports["camera_landmark"], ports["camera_hue"],
                            ports["camera_occupancy"]))
        S.camera_colour(ports["camera_landmark"], ports["camera_hue"], *self._colour,
                        out=ports["camera_colour"])

        # proximity: the walls (behind everything, so only these rays need them), obstacles,
        # and the exact depth of landmarks only when one is within reach of a ray (rare)
        rays = dirs[:, P:]
        if min(x, W - x, y, H - y) < r + prox_range:
            near = S.box_depth(x, y, rays, W, H)
        else:
            near = self._far.copy()
        if self._n_obstacle_edges:
            np.minimum(near, t_ob[:, P:].min(axis=0), out=near)
        if len(key) and key[:, P:].min() < reach:
            t_lm = S.ray_circle_depth(x, y, rays, self._centres, self._radii)
            np.minimum(near, t_lm.min(axis=0), out=near)
        S.proximity_values(near, r, prox_range, out=ports["proximity"])

        theta_c = th + compass_sd * n_compass
        code = S.compass_code(theta_c, self._preferred, out=ports["compass"])
        ds = S.step_length(x - x0, y - y0, 0.5 * (th0 + th)) * (1.0 + odo_sd * n_odo)
        odo = ports["odometry"]
        odo[0] = ds
        odo[1] = theta_c % S.TWO_PI
        np.multiply(code, ds, out=ports["odometry_code"])

        fx, fy = self._feeder
        left, right = S.odour_pair(x, y, th, lateral, forward, fx, fy, sigma)
        odour = ports["odour"]
        odour[0] = max(0.0, left + odour_sd * n_left)
        odour[1] = max(0.0, right + odour_sd * n_right)

        contact = ports["contact"]
        contact[0] = 1.0 if S.discs_touch((x, y), r, self._nest, nest_r) else 0.0
        contact[1] = 1.0 if S.discs_touch((x, y), r, self._feeder, feeder_r) else 0.0
        self._last = (x, y, th)

    # ------------------------------------------------------------------ checkpoints

    def get_state(self) -> dict[str, Any]:
        """Snapshot (as bytes) everything that evolves, the pymunk space included.

        The space pickles with its cached contact impulses, so a restored module continues
        bit-identically. The module's random stream state is included as well, so the
        module is self-contained even if the simulator does not restore ``ctx.rng``.
        """
        skip = ("params", "ctx", "_ports", "_last_outputs")
        state = {k: v for k, v in self.__dict__.items() if k not in skip}
        return {
            "blob": pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL),
            "ports": {k: v.copy() for k, v in self._ports.items()},
            "rng": self.ctx.rng.bit_generator.state,
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`get_state` snapshot (output values go into the bound arrays)."""
        self.__dict__.update(pickle.loads(state["blob"]))
        for k, v in state["ports"].items():
            self._ports[k][:] = v
        self.ctx.rng.bit_generator.state = state["rng"]
