"""The proximity ring: depth to the arena walls and the reading ``1 - d/range``.

The walls matter only to the proximity rays (the camera sees them as background), so
:func:`box_depth` gives them in closed form rather than as segments.
"""

from __future__ import annotations

import numpy as np


def box_depth(x: float, y: float, dirs: np.ndarray, width: float, height: float) -> np.ndarray:
    """Distance from a point inside ``[0, width] x [0, height]`` to the boundary along each ray.

    The slab method: along each axis the ray leaves the box at the larger of the two plane
    distances ``(0 - p) / u`` and ``(size - p) / u``; the exit is the nearer of the two axes.

    Returns
    -------
    numpy.ndarray
        ``(N,)`` distances.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / dirs
        # fmax ignores the nan of 0 * inf (a ray parallel to a wall the point lies on)
        t = np.fmax(np.array([[-x], [-y]]) * inv, np.array([[width - x], [height - y]]) * inv)
    return t.min(axis=0)


def proximity_values(distance: np.ndarray, robot_radius: float, range_: float,
                     out: np.ndarray | None = None) -> np.ndarray:
    """Proximity reading ``1 - d/range`` from centre distances, 0 beyond the range.

    Parameters
    ----------
    distance : numpy.ndarray
        Distance from the robot centre to the first surface along each ray (``inf`` = none).
    robot_radius : float
        Rays start at the robot's rim, so ``d = distance - robot_radius``.
    range_ : float
        Sensor range beyond the rim.
    out : numpy.ndarray, optional
        Array to write into.

    Returns
    -------
    numpy.ndarray
        Values in [0, 1]: 1 at contact, falling linearly to 0 at ``range_``.
    """
    v = np.subtract(robot_radius + range_, distance, out=out)
    v *= 1.0 / range_
    np.maximum(v, 0.0, out=v)
    return np.minimum(v, 1.0, out=v)
