"""Angles and frames: angle wrapping, unit vectors and the egocentric-to-world rotation.

Allocentric angles are counter-clockwise from +x; egocentric ones counter-clockwise from the
heading. Ray sets are ``(2, N)`` arrays of unit directions (row 0 x, row 1 y).
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np
from numpy.typing import ArrayLike

from ..popcode import TWO_PI


@overload
def wrap_angle(a: float) -> float: ...
@overload
def wrap_angle(a: ArrayLike) -> np.ndarray: ...
def wrap_angle(a: float | ArrayLike) -> float | np.ndarray:
    """Wrap angles to (-pi, pi].

    Parameters
    ----------
    a : float or numpy.ndarray
        Angles in radians.

    Returns
    -------
    float or numpy.ndarray
        The same angles in (-pi, pi].
    """
    if isinstance(a, float):
        # the scalar path runs every tick: math is ~10x cheaper than a numpy round trip
        return math.pi - (math.pi - a) % TWO_PI
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), TWO_PI)


def unit_vectors(angles: ArrayLike) -> np.ndarray:
    """Return the ``(2, N)`` unit vectors of ``angles`` (radians)."""
    a = np.asarray(angles, dtype=float)
    return np.stack([np.cos(a), np.sin(a)])


def world_directions(local_dirs: np.ndarray, heading: float) -> np.ndarray:
    """Rotate egocentric ray directions ``(2, N)`` into the world frame for ``heading``."""
    c = np.cos(heading)
    s = np.sin(heading)
    return np.array([[c, -s], [s, c]]) @ local_dirs
