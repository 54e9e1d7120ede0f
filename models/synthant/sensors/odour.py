"""The odour field of the feeder and the two odour sensors either side of the heading line.

Noise is not drawn here: the arena adds it to the noise-free values.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike


def odour_concentration(points: ArrayLike, feeder: ArrayLike, sigma: float) -> np.ndarray:
    """Odour field ``C(x) = exp(-|x - x_f|^2 / (2 sigma^2))`` at ``points`` ``(..., 2)``."""
    d = np.asarray(points, dtype=float) - np.asarray(feeder, dtype=float)
    return np.exp(-(d * d).sum(axis=-1) / (2.0 * sigma * sigma))


def odour_pair(x: float, y: float, heading: float, lateral: float, forward: float,
               fx: float, fy: float, sigma: float) -> tuple[float, float]:
    """Noise-free odour at the left and right sensors (scalar version for the tick loop).

    Equal to :func:`odour_concentration` at :func:`odour_sensor_positions`.
    """
    c, s = math.cos(heading), math.sin(heading)
    cx, cy = x + forward * c - fx, y + forward * s - fy
    k = -0.5 / (sigma * sigma)
    lx, ly = cx - lateral * s, cy + lateral * c
    rx, ry = cx + lateral * s, cy - lateral * c
    return math.exp(k * (lx * lx + ly * ly)), math.exp(k * (rx * rx + ry * ry))


def odour_sensor_positions(
    x: float, y: float, heading: float, lateral: float, forward: float = 0.0
) -> np.ndarray:
    """Positions ``(2, 2)`` of the left (row 0) and right (row 1) odour sensors.

    They sit ``lateral`` to either side of the heading line and ``forward`` ahead of the centre.
    """
    c, s = np.cos(heading), np.sin(heading)
    fx, fy = x + forward * c, y + forward * s
    # the left normal of heading (c, s) is (-s, c)
    return np.array([[fx - lateral * s, fy + lateral * c], [fx + lateral * s, fy - lateral * c]])
