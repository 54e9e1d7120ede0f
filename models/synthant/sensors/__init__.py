"""Pure geometry and sensing functions of the SyntheticAnt arena.

Everything here is a function of arrays and scalars: no pymunk, no module state, no hidden
random numbers (noise is passed in as standard-normal draws). The arena module calls these every
tick, and the tests check them against hand-computed answers. The population codes the sensors
write (the compass code, the hue channels) are :mod:`synthant.popcode`'s.

Conventions
-----------
* SI units (m, rad). Angles are allocentric, counter-clockwise from +x; a heading ``theta``
  points along ``(cos theta, sin theta)``.
* Egocentric angles are counter-clockwise from the heading: +90 deg is to the robot's left.
* Ray sets are given as a ``(2, N)`` array of unit directions in the *world* frame (row 0 the
  x components, row 1 the y components). :func:`world_directions` rotates a fixed egocentric
  set by the current heading, which is the only per-tick trigonometry the camera needs.
* Depth matrices have one row per object and one column per ray, ``inf`` where the ray misses.

The camera is computed analytically, not by casting rays through pymunk: one vectorised pass
over all landmark circles and obstacle edges per tick (the walls, always behind everything,
only matter to the proximity rays, where :func:`box_depth` gives them in closed form). These
numpy functions are the reference (and what the arena runs without numba, ~190 us per tick);
:mod:`~synthant.sensors.kernels` computes the same ports, bit for bit, in one compiled call
(~10 us per tick).

Modules
-------
* :mod:`~synthant.sensors.frames`: angle wrapping, unit vectors, egocentric -> world rotation.
* :mod:`~synthant.sensors.rays`: closed-form ray depths to circles and one-sided segments.
* :mod:`~synthant.sensors.camera`: pixel directions and the occluded camera image.
* :mod:`~synthant.sensors.colour`: the retinotopic colour map of the camera's landmark pixels.
* :mod:`~synthant.sensors.proximity`: wall depths and the proximity ring's readings.
* :mod:`~synthant.sensors.odour`: the feeder's odour field and the two odour sensors.
* :mod:`~synthant.sensors.body`: the odometric step and disc contact.
* :mod:`~synthant.sensors.kernels`: all of the above as one compiled kernel per tick.
* :mod:`~synthant.sensors.fused`: 2-term dot products rounded as numpy's ``matmul`` rounds them.

Every public name of the numpy modules is importable from :mod:`synthant.sensors` itself, as
the arena uses it.
"""

from ..popcode import TWO_PI
from .body import discs_touch, step_length
from .camera import camera_image, pixel_angles
from .colour import camera_colour, pixel_sectors
from .frames import unit_vectors, world_directions, wrap_angle
from .odour import odour_concentration, odour_pair, odour_sensor_positions
from .proximity import box_depth, proximity_values
from .rays import Segments, polygon_edges, ray_circle_depth, ray_circle_key, ray_segment_depth

__all__ = [
    "TWO_PI",
    "Segments",
    "box_depth",
    "camera_colour",
    "camera_image",
    "discs_touch",
    "odour_concentration",
    "odour_pair",
    "odour_sensor_positions",
    "pixel_angles",
    "pixel_sectors",
    "polygon_edges",
    "proximity_values",
    "ray_circle_depth",
    "ray_circle_key",
    "ray_segment_depth",
    "step_length",
    "unit_vectors",
    "world_directions",
    "wrap_angle",
]
