"""The ``synthant.arena`` module: robot, world and sensors stepped once per tick.

:class:`Arena` builds the layout and the pymunk world from :class:`ArenaParams`, drives the robot
from the motor port, senses (:mod:`synthant.sensors`) into its output ports and publishes the
arena's geometry for the modules that need it. The ports are documented in
:mod:`synthant.arena`.
"""

from __future__ import annotations

import json
import math
import pickle
from collections.abc import Mapping
from typing import Any

import numpy as np

from neurosim.plugin import MODULES, ExportHints, Module, ModuleContext, Port, Trace

from .. import sensors as S
from ..export import arena_hints
from ..layouts import LandmarkState, apply_manipulations, build_layout
from ..replay import load_track
from ..world import World
from . import panel
from .geometry import ArenaFacts
from .params import ArenaParams
from .sensing import PORTS, make_sensing

_NOISE_BLOCK = 256  # ticks of noise drawn per Generator call: one call costs as much as a tick


@MODULES.register("synthant.arena")
class Arena(Module):
    """The SyntheticAnt's robot, arena and sensors (ports: see :mod:`synthant.arena`).

    Parameters
    ----------
    params : ArenaParams
        Validated parameters.
    ctx : ModuleContext
        ``dt``, ``rng`` and the episode/event hooks.
    """

    Params = ArenaParams
    params: ArenaParams

    def __init__(self, params: ArenaParams, ctx: ModuleContext):
        super().__init__(params, ctx)
        p = params
        seed = getattr(p.arena, "seed", None)
        layout_rng = (np.random.default_rng(seed) if seed is not None
                      else ctx.stream("layout"))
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
        # the sensors' port arrays in the order the sensing takes them (rebound with _ports)
        self._sensor_ports = tuple(self._ports[name] for name in PORTS)
        self._sensing = make_sensing(p, self.layout)
        self._nest = (float(self.layout.nest[0]), float(self.layout.nest[1]))
        m = p.motor
        self._motor = (m.v_max, m.omega_max, m.speed_noise, m.omega_noise)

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
        self._sensing.set_landmarks(lm.positions[present].copy(), lay.radii[present].copy(),
                                    lay.hues[present] / S.TWO_PI, present, len(lay.names))
        if self.track is not None:
            x, y, th = (float(v) for v in self.track[0])
        else:
            st = self.params.start
            x, y = st.position if st.position is not None else self._nest
            if st.heading_deg is not None:
                th = math.radians(st.heading_deg)
            elif draw_heading:
                th = float(self.ctx.stream("heading", index).uniform(-math.pi, math.pi))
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
        self._sensor_ports = tuple(self._ports[name] for name in PORTS)
        self._last_outputs = outputs

    def on_episode_start(self, index: int) -> None:
        """Apply the episode's manipulations, rebuild the world, put the robot at the start."""
        events = apply_manipulations(self.params.manipulations, index, self.layout,
                                     self.landmarks, self.ctx.stream("manipulation", index))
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

    def geometry(self) -> ArenaFacts:
        """Publish the arena's geometry for other modules (read through ``ctx.peers``).

        Derived from the parameters and the built layout, so it is the same on every call.
        """
        p, lay = self.params, self.layout
        return ArenaFacts(
            width=lay.width, height=lay.height, diagonal=math.hypot(lay.width, lay.height),
            landmark_radius=p.arena.landmark_radius, pixels=p.camera.pixels,
            pixel_width=math.radians(p.camera.fov_deg) / p.camera.pixels,
            r_det=p.encounter.radius, hysteresis=p.encounter.hysteresis,
            robot_radius=p.robot.radius,
        )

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

    @classmethod
    def export_hints(cls, trace: Trace, name: str) -> ExportHints:
        """Name pose, heading, nest, feeder, landmarks, resolution time (:mod:`synthant.export`)."""
        return arena_hints(trace, name)

    def view_panel(self) -> dict[str, Any]:
        """Offer the live view the arena's panel (:mod:`synthant.arena.panel`)."""
        return {"kind": "arena", "scene": panel.scene(self)}

    def view_state(self) -> dict[str, Any]:
        """Return the panel's state: pose, landmarks, the peer's search."""
        return panel.state(self)

    def view_replay(self, rows: Mapping[str, np.ndarray]) -> dict[str, Any]:
        """Return the panel's state from a trace's recorded pose."""
        return panel.replay(rows)

    def step(self, inputs: dict[str, np.ndarray], outputs: dict[str, np.ndarray]) -> None:
        """Drive one tick (or follow the replay track), sense, and check for the feeder.

        On the episode's closing tick the robot holds still and the ports keep the last
        tick's reading (the episode is over; the tick lets the circuit carry it).
        """
        if self.ctx.closing:
            return
        if outputs is not self._last_outputs:
            self._bind(outputs)
        noise = self._noise_row()
        before = self._last
        if self.track is None:
            self._move(inputs.get("motor"), noise)
        else:
            self._follow(self.track)
        self._tick_in_episode += 1
        self._sense(*before, *self._last, noise)
        if self._ports["contact"][1] > 0.0 and not self._goal:
            self._goal = True
            x, y = self._last[0], self._last[1]
            self.ctx.emit("goal", x=x, y=y, t=self._tick_in_episode * self.ctx.dt)
            if self.params.end_on_goal:
                self.ctx.end_episode("goal")

    # ------------------------------------------------------------------ tick phases

    def _move(self, motor: np.ndarray | None, noise: np.ndarray) -> None:
        """Turn the motor rates into a noisy (v, omega) and run the physics for one tick."""
        v_max, omega_max, speed_noise, omega_noise = self._motor
        if motor is None:
            v = w = 0.0
        else:
            f, b, left, right = motor.tolist()
            # each rate clipped to [0, 1]
            v = v_max * (min(1.0, max(0.0, f)) - min(1.0, max(0.0, b)))
            w = omega_max * (min(1.0, max(0.0, left)) - min(1.0, max(0.0, right)))
        n_speed, n_omega = noise[:2].tolist()
        v *= 1.0 + speed_noise * n_speed
        w += omega_noise * n_omega
        self.world.drive(v, w, self.ctx.dt)
        self._last = self.world.pose()

    def _follow(self, track: np.ndarray) -> None:
        """Replay: put the robot at the ``track``'s pose for the end of this tick."""
        k = self._tick_in_episode + 1
        last = len(track) - 1
        if k >= last:
            k = last
            if self.params.replay_end == "end" and not self._track_ended:
                self._track_ended = True
                self.ctx.end_episode("track_end")
        x, y, th = (float(v) for v in track[k])
        self.world.set_pose(x, y, th)
        self._last = (x, y, th)

    def _sense(self, x0: float, y0: float, th0: float, x: float, y: float, th: float,
               noise: np.ndarray | None = None) -> None:
        """Compute every output port at pose ``(x, y, th)`` after a move from ``(x0, y0, th0)``.

        The caller has already made ``(x, y, th)`` the current pose ``_last``.
        """
        if noise is None:
            noise = self._noise_row()
        self._sensing.sense(x0, y0, th0, x, y, th, noise, self._sensor_ports, self.pose)

    # ------------------------------------------------------------------ checkpoints

    def get_state(self) -> dict[str, Any]:
        """Snapshot (as bytes) everything that evolves, the pymunk space included.

        The space pickles with its cached contact impulses, so a restored module continues
        bit-identically. The module's random stream state is included as well, so the
        module is self-contained even if the simulator does not restore ``ctx.rng``.
        """
        skip = ("params", "ctx", "_ports", "_last_outputs", "_sensor_ports")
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
