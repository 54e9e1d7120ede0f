"""Plane geometry of layouts: containment, convexity, point-polygon distances, clearances."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .resolved import Layout

#: a point: ``(x, y)`` as a sequence or a ``(2,)`` array
Point = Sequence[float] | np.ndarray


def distance(p: Point, q: Point) -> float:
    """Euclidean distance between the points ``p`` and ``q``."""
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


def point_segment_distance(p: Point, a: Point, b: Point) -> float:
    """Euclidean distance from point ``p`` to segment ``a b``."""
    p, a, b = (np.asarray(z, dtype=float) for z in (p, a, b))
    e = b - a
    ee = float(e @ e)
    t = 0.0 if ee == 0.0 else min(1.0, max(0.0, float((p - a) @ e) / ee))
    return float(np.hypot(*(p - a - t * e)))


def point_in_polygon(p: Point, poly: np.ndarray | Sequence[Point]) -> bool:
    """Even-odd test: whether ``p`` lies inside the polygon."""
    x, y = float(p[0]), float(p[1])
    odd = False
    v = np.asarray(poly, dtype=float)
    for (x1, y1), (x2, y2) in zip(v, np.roll(v, -1, axis=0), strict=True):
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            odd = not odd
    return odd


def point_polygon_distance(p: Point, poly: np.ndarray | Sequence[Point]) -> float:
    """Distance from ``p`` to a polygon (0 inside it)."""
    if point_in_polygon(p, poly):
        return 0.0
    v = np.asarray(poly, dtype=float)
    w = np.roll(v, -1, axis=0)
    return min(point_segment_distance(p, a, b) for a, b in zip(v, w, strict=True))


def clearance_gap(layout: Layout, q: Point, radius: float, others: np.ndarray,
                  other_radii: np.ndarray) -> float:
    """Smallest rim-to-surface gap of a disc ``(q, radius)`` to everything in the arena.

    Walls, obstacles, the nest and feeder discs and the discs ``others`` ``(K, 2)`` with
    ``other_radii`` all count; a negative value means overlap.
    """
    x, y = float(q[0]), float(q[1])
    gaps = [x - radius, layout.width - x - radius, y - radius, layout.height - y - radius,
            distance(q, layout.nest) - radius - layout.nest_radius,
            distance(q, layout.feeder) - radius - layout.feeder_radius]
    gaps += [point_polygon_distance(q, o) - radius for o in layout.obstacles]
    if len(others):
        d = np.hypot(others[:, 0] - x, others[:, 1] - y) - other_radii - radius
        gaps.append(float(d.min()))
    return min(gaps)
