"""Ray casting in closed form: the depth along each ray to circles and one-sided segments.

Depth matrices have one row per object and one column per ray, ``inf`` where the ray misses:
the per-ray reductions (``min(axis=0)``) then run over contiguous rows, several times faster in
numpy than reducing the short axis of the transposed layout. The camera uses these for the
landmark circles and the obstacle edges (:func:`polygon_edges`), the proximity ring as well.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike


def _chord_terms(x, y, dirs, centres, radii):
    """Return ``s = (c - p).u`` ``(M, N)``, ``k = |c - p|^2 - R^2`` ``(M,)`` and the hits.

    A ray hits a circle iff ``s >= sqrt(max(k, 0))`` (see :func:`ray_circle_depth`).
    """
    rel = centres - (x, y)
    s = rel @ dirs
    k = (rel * rel).sum(axis=1) - radii * radii
    return s, k, s >= np.sqrt(np.maximum(k, 0.0))[:, None]


def ray_circle_depth(
    x: float, y: float, dirs: np.ndarray, centres: np.ndarray, radii: np.ndarray
) -> np.ndarray:
    """Distance from ``(x, y)`` along each ray to the first point of each circle.

    With ``s = (c - p).u`` and ``k = |c - p|^2 - R^2``, a ray hits the circle iff
    ``s >= sqrt(k)`` (its direction lies within the half-angle ``asin(R/|c - p|)`` of the
    centre's bearing, tangent rays included), at ``t = s - sqrt(s^2 - k)``. A miss, or a circle
    behind the origin, gives ``inf``. From inside a circle (``k < 0``) every ray with ``s >= 0``
    "hits" it at a depth ``<= 0``: the circle fills the forward half-view and reads as contact.

    Parameters
    ----------
    x, y : float
        Ray origin.
    dirs : numpy.ndarray
        ``(2, N)`` unit ray directions (world frame).
    centres : numpy.ndarray
        ``(M, 2)`` circle centres.
    radii : numpy.ndarray
        ``(M,)`` circle radii.

    Returns
    -------
    numpy.ndarray
        ``(M, N)`` distances, ``inf`` where there is no hit.
    """
    s, k, covered = _chord_terms(x, y, dirs, centres, radii)
    disc = s * s
    disc -= k[:, None]
    np.maximum(disc, 0.0, out=disc)
    np.sqrt(disc, out=disc)
    return np.where(covered, s - disc, np.inf)


def ray_circle_key(
    x: float, y: float, dirs: np.ndarray, centres: np.ndarray, radii: np.ndarray
) -> np.ndarray:
    """Occlusion key of each circle along each ray: cheaper than the depth, same order.

    Where a ray hits a circle (the test of :func:`ray_circle_depth`) the key is
    ``s = (c - p).u``, the distance to the midpoint of the chord the ray cuts; elsewhere
    ``inf``. The chord lies inside the disc and disjoint objects cut disjoint intervals from
    a ray, so comparing chord midpoints of circles with each other, or with the entry depth of
    any other convex object, orders them exactly as their true depths do (the nearest one is
    the visible one), while skipping the square root.

    Returns
    -------
    numpy.ndarray
        ``(M, N)`` keys, ``inf`` where there is no hit.
    """
    s, _, covered = _chord_terms(x, y, dirs, centres, radii)
    return np.where(covered, s, np.inf)


class Segments:
    """One-sided line segments ``a -> b`` prepared for :func:`ray_segment_depth`.

    A segment is seen only from the side its normal ``n = (e_y, -e_x)`` (``e = b - a``)
    points to: the outside, for the edges of a counter-clockwise polygon
    (:func:`polygon_edges` orients them so). From outside a convex polygon the first surface a
    ray meets is always such a front face, so one-sided edges give the exact depth with fewer
    operations (no division to locate the hit). The per-segment terms are computed once, since
    the scene is fixed within an episode.

    Parameters
    ----------
    a, b : array_like
        ``(S, 2)`` segment end points.
    """

    def __init__(self, a: ArrayLike, b: ArrayLike) -> None:
        self.a = np.asarray(a, dtype=float).reshape(-1, 2)
        self.b = np.asarray(b, dtype=float).reshape(-1, 2)
        e = self.b - self.a
        self.ex = e[:, 0].copy()
        self.ey = e[:, 1].copy()
        # u x e = ux*ey - uy*ex = n . u
        self.n_e = np.ascontiguousarray(np.stack([e[:, 1], -e[:, 0]], axis=1))
        # (a - p) x u = n_a . u + (py*ux - px*uy)
        self.n_a = np.ascontiguousarray(np.stack([-self.a[:, 1], self.a[:, 0]], axis=1))
        # (a - p) x e = a x e - (px*ey - py*ex)
        self.axe = self.a[:, 0] * e[:, 1] - self.a[:, 1] * e[:, 0]

    def __len__(self) -> int:
        return len(self.a)


def ray_segment_depth(x: float, y: float, dirs: np.ndarray, segments: Segments) -> np.ndarray:
    """Distance from ``(x, y)`` along each ray to each one-sided segment.

    With ``e = b - a`` and normal ``n = (e_y, -e_x)``, the ray ``p + t u`` meets the segment's
    line at ``t = ((a - p) x e) / (u x e)`` and the segment at ``lam = ((a - p) x u) / (u x e)``.
    It hits the segment's front face iff ``p`` is on the normal side (``(a - p) x e < 0``), the
    ray runs against the normal (``u x e < 0``, which then means ``t > 0``) and
    ``0 <= lam <= 1``, i.e. ``u x e <= (a - p) x u <= 0``: no division except for the hits.

    Parameters
    ----------
    x, y : float
        Ray origin.
    dirs : numpy.ndarray
        ``(2, N)`` unit ray directions (world frame).
    segments : Segments
        ``S`` prepared segments.

    Returns
    -------
    numpy.ndarray
        ``(S, N)`` distances, ``inf`` where there is no hit (back faces included).
    """
    den = segments.n_e @ dirs
    lam = (segments.n_a + (y, -x)) @ dirs
    axe = segments.axe - (x * segments.ey - y * segments.ex)
    hit = den < 0
    hit &= lam <= 0
    hit &= lam >= den
    hit &= (axe < 0)[:, None]
    t = np.full(den.shape, np.inf)
    np.divide(axe[:, None], den, out=t, where=hit)
    return t


def polygon_edges(polygons: Iterable[ArrayLike]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Edges of closed polygons as segment arrays, oriented counter-clockwise.

    Parameters
    ----------
    polygons : sequence of array_like
        Each a ``(V, 2)`` vertex list in either orientation (the closing edge is implied).

    Returns
    -------
    a, b : numpy.ndarray
        ``(S, 2)`` edge start and end points, each polygon counter-clockwise so that the
        edge normals ``(e_y, -e_x)`` point outwards (see :class:`Segments`).
    owner : numpy.ndarray
        ``(S,)`` int index of the polygon each edge belongs to.
    """
    a, b, owner = [], [], []
    for k, poly in enumerate(polygons):
        v = np.asarray(poly, dtype=float).reshape(-1, 2)
        w = np.roll(v, -1, axis=0)
        if (v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]).sum() < 0:  # clockwise: reverse
            v = v[::-1]
        a.append(v)
        b.append(np.roll(v, -1, axis=0))
        owner.append(np.full(len(v), k))
    if not a:
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, dtype=int)
    return np.concatenate(a), np.concatenate(b), np.concatenate(owner)
