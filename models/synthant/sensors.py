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
  That layout keeps the per-ray reductions (``min(axis=0)``) over contiguous rows, which is
  several times faster in numpy than reducing the short axis of the transposed layout.

The camera is computed analytically, not by casting rays through pymunk: one vectorised pass
over all landmark circles and obstacle edges per tick (the walls, always behind everything,
only matter to the proximity rays, where :func:`box_depth` gives them in closed form). That
keeps the whole sensor suite at a few tens of microseconds per tick.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import overload

import numpy as np
from numpy.typing import ArrayLike

from .popcode import TWO_PI, von_mises_code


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


def pixel_angles(n: int, fov: float = TWO_PI) -> np.ndarray:
    """Egocentric centre angles of ``n`` equal camera pixels spanning ``fov``.

    Pixels are centred on the heading and ordered counter-clockwise: with the default 360 deg
    field of view, pixel 0 looks just clockwise of straight back, pixels ``n/2 - 1`` and
    ``n/2`` straddle straight ahead, and the left half of the image is ``n/2 ..  n-1``.

    Parameters
    ----------
    n : int
        Number of pixels.
    fov : float
        Field of view in radians (at most 2 pi).

    Returns
    -------
    numpy.ndarray
        ``(n,)`` angles ``-fov/2 + (i + 1/2) fov/n``.
    """
    return -fov / 2.0 + (np.arange(n) + 0.5) * (fov / n)


def unit_vectors(angles: ArrayLike) -> np.ndarray:
    """Return the ``(2, N)`` unit vectors of ``angles`` (radians)."""
    a = np.asarray(angles, dtype=float)
    return np.stack([np.cos(a), np.sin(a)])


def world_directions(local_dirs: np.ndarray, heading: float) -> np.ndarray:
    """Rotate egocentric ray directions ``(2, N)`` into the world frame for ``heading``."""
    c = np.cos(heading)
    s = np.sin(heading)
    return np.array([[c, -s], [s, c]]) @ local_dirs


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


def camera_image(
    key_landmark: np.ndarray,
    t_obstacle: np.ndarray,
    hue: np.ndarray,
    max_range: float = np.inf,
    out: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-pixel landmark mask, hue and occupancy with occlusion.

    Each pixel shows the nearest surface along its centre ray. The walls are the background:
    every landmark and obstacle stands inside the arena, so a wall is never in front of one,
    and wall pixels carry no occupancy.

    Parameters
    ----------
    key_landmark : numpy.ndarray
        ``(L, P)`` occlusion keys (:func:`ray_circle_key`) or depths
        (:func:`ray_circle_depth`) of the landmark circles.
    t_obstacle : numpy.ndarray
        ``(S, P)`` depths of the obstacle edges (:func:`ray_segment_depth`).
    hue : numpy.ndarray
        ``(L,)`` value written for each landmark (e.g. hue as a fraction of a turn).
    max_range : float
        Nothing farther than this is seen (landmarks are compared by their key, i.e. to within
        one radius).
    out : tuple of three numpy.ndarray, optional
        ``(P,)`` float arrays to write the results into (the output ports), saving copies.

    Returns
    -------
    landmark : numpy.ndarray
        ``(P,)`` 1.0 where a landmark is the nearest visible surface, else 0.
    hue_img : numpy.ndarray
        ``(P,)`` that landmark's ``hue``, 0 elsewhere.
    occupancy : numpy.ndarray
        ``(P,)`` 1.0 where a landmark or an obstacle is seen, else 0.
    """
    n = key_landmark.shape[1]
    lm, hue_img, occ = out if out is not None else (np.empty(n), np.empty(n), np.empty(n))
    has_lm, has_ob = len(key_landmark) > 0, len(t_obstacle) > 0
    tl = key_landmark.min(axis=0) if has_lm else np.full(n, np.inf)
    if has_ob:
        to = t_obstacle.min(axis=0)
        # strict "<" also rejects pixels where both are inf (nothing but wall)
        np.less(tl, to, out=lm)
        is_ob = to < tl
        if max_range < np.inf:
            is_ob &= to <= max_range
    else:
        np.less(tl, np.inf, out=lm)
        is_ob = None
    if max_range < np.inf:
        lm *= tl <= max_range
    if has_lm:
        # which landmark is nearest: the one whose key equals the minimum (ties have measure
        # zero); a matrix product is cheaper here than argmin over the short axis
        np.matmul(hue, key_landmark == tl, out=hue_img)
        hue_img *= lm
    else:
        hue_img.fill(0.0)
    if is_ob is None:
        occ[:] = lm
    else:
        np.add(lm, is_ob, out=occ)
    return lm, hue_img, occ


def pixel_sectors(pixels: int, sectors: int) -> np.ndarray:
    """Sector of each camera pixel: ``floor((i + 1/2) sectors / pixels)``.

    Sectors split the field of view into ``sectors`` equal parts in the pixels' order (sector
    0 starts just clockwise of straight back for the 360 deg camera, counter-clockwise on);
    a pixel belongs to the sector holding its centre ray. 180 pixels and 36 sectors give 5
    pixels (10 deg) per sector, and sectors 17 | 18 straddle straight ahead.

    Returns
    -------
    numpy.ndarray
        ``(pixels,)`` intp sector indices in ``[0, sectors)``.
    """
    return np.floor((np.arange(pixels) + 0.5) * (sectors / pixels)).astype(np.intp)


def camera_colour(landmark: np.ndarray, hue: np.ndarray, sector: np.ndarray, sectors: int,
                  channels: int, kappa: float, out: np.ndarray | None = None) -> np.ndarray:
    """Retinotopic colour map: the hue tuning of the landmark pixels summed per sector.

    Cell ``(s, k)`` (flat index ``k * sectors + s``, i.e. row-major ``[channels, sectors]``
    with the sector along x) is ``sum over landmark pixels p in sector s of c_k(h_p)``
    (:func:`synthant.popcode.von_mises_code`). Each landmark pixel contributes exactly 1, so a
    sector's column sums to its number of landmark pixels and the whole map to the landmark
    pixel count.
    Only the landmark pixels are evaluated, with one ``bincount``.

    Parameters
    ----------
    landmark : numpy.ndarray
        ``(P,)`` landmark mask of the camera (:func:`camera_image`).
    hue : numpy.ndarray
        ``(P,)`` hue image in turns (0 where no landmark is seen).
    sector : numpy.ndarray
        ``(P,)`` sector of each pixel (:func:`pixel_sectors`).
    sectors, channels : int
        Map size.
    kappa : float
        Tuning concentration.
    out : numpy.ndarray, optional
        ``(channels * sectors,)`` array to write into.

    Returns
    -------
    numpy.ndarray
        ``(channels * sectors,)`` map, all zero when no landmark is seen.
    """
    n = sectors * channels
    if out is None:
        out = np.zeros(n)
    idx = np.flatnonzero(landmark)
    if len(idx) == 0:
        out.fill(0.0)
        return out
    c = von_mises_code(hue[idx], channels, kappa)
    bins = sector[idx][:, None] + np.arange(0, n, sectors)
    out[:] = np.bincount(bins.ravel(), weights=c.ravel(), minlength=n)
    return out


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


def step_length(dx: float, dy: float, heading_mid: float) -> float:
    """Odometric step: the displacement projected on the (mid-tick) heading.

    While the robot slides along a wall this is smaller than the commanded step, as wheel
    slip would make it; driving backwards gives a negative step (docs/model.md §10.4).
    """
    return dx * np.cos(heading_mid) + dy * np.sin(heading_mid)


def discs_touch(p: Sequence[float], r1: float, q: Sequence[float], r2: float) -> bool:
    """Whether discs ``(p, r1)`` and ``(q, r2)`` overlap or touch."""
    dx = p[0] - q[0]
    dy = p[1] - q[1]
    return dx * dx + dy * dy <= (r1 + r2) ** 2
