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
                                   ticks it is a non-negative HDA population (model.md §1.3); decode
                                   from ``a_j - mean(a)``.
``odour``           2              ``[left, right]`` odour ``C + N(0, noise^2)`` clipped at 0,
                                   sensors ``lateral`` [0.03 m] left/right of the centre.
``contact``         2              ``[nest, feeder]``: 1 while the robot's disc touches that
                                   disc, else 0.
==================  =============  ===========================================================

Recorded: ``pose`` = ``[x, y, heading]`` (m, m, rad in (-pi, pi]) every recorded tick; per
episode ``landmarks`` ``(L, 2)`` (NaN rows for removed landmarks). Events: ``manipulation``
(per changed landmark, at episode start) and ``goal`` (at feeder contact).

Published: :meth:`Arena.geometry` returns an :class:`ArenaFacts` (arena size and diagonal,
landmark radius, camera pixel width, encounter radius r_det and hysteresis, robot radius), the
one source of these numbers for the contextual module and the memory (``ctx.peers`` in their
``init()``).

Parameters (YAML ``params:``; every key optional, defaults from docs/model.md §1.1, §5 and §10)::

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
    encounter: {radius: 0.30, hysteresis: 0.05}  # r_det, published by geometry()
    end_on_goal: true
    replay: null                  # or path/to/track.csv (relative to the working directory)
    replay_end: hold              # or "end": end the episode with "track_end"

Random streams: per-tick noise comes from ``ctx.rng`` (drawn in blocks). Layout placements
and each episode's displacements and start heading come from the named streams
``ctx.stream("layout")``, ``ctx.stream("manipulation", k)`` and ``ctx.stream("heading", k)``,
so they depend only on the system seed and the episode index, not on how long earlier
episodes ran.
"""

from .geometry import ArenaFacts
from .module import Arena
from .params import (
    ArenaParams,
    CameraParams,
    CompassParams,
    EncounterParams,
    MotorParams,
    OdometryParams,
    OdourParams,
    ProximityParams,
    StartParams,
)

__all__ = [
    "Arena",
    "ArenaFacts",
    "ArenaParams",
    "CameraParams",
    "CompassParams",
    "EncounterParams",
    "MotorParams",
    "OdometryParams",
    "OdourParams",
    "ProximityParams",
    "StartParams",
]
