"""The sensors as compiled kernels: one call per tick computes every sensor port.

The same computations as the numpy functions of :mod:`synthant.sensors`, written as loops over
preallocated arrays (:func:`neurosim.plugin.jit`: numba when it imports, plain Python
otherwise), in the same order of floating-point operations, so the ports are bit-identical to
the numpy path's: the 2-term dot products round as numpy's ``matmul`` does
(:mod:`~synthant.sensors.fused`), the hue tuning's per-pixel sum is numpy's pairwise sum, and
``%`` is the floor remainder of both Python and numpy. Nothing is allocated per call (but for
more than 128 hue channels, see :func:`pairwise_sum`).

Array layouts (built once per episode or layout by the caller):

``lm``
    ``(4, M)`` present landmarks: centre x, centre y, radius squared, hue in turns.
``seg``
    ``(11, S)`` one-sided obstacle edges (:class:`~synthant.sensors.rays.Segments`): the normal
    ``n_e`` (2 rows), ``n_a`` (2 rows), ``a x e``, ``e_x``, ``e_y``, ``a`` (2 rows), ``b`` (2).
``consts``
    the scalars, in the order of :data:`CONSTS`.
``work``
    float scratch of :func:`work_shape`: rows 0-1 the world ray directions, 2-6 per-landmark
    terms (offset x, y, ``sqrt(max(k, 0))``, ``k``, noisy hue), 7-9 per-edge terms, 10 the
    hue tuning of one pixel, 11-13 per pixel the nearest landmark key, its hue and the nearest
    edge depth, 14 onwards the landmark keys of the proximity rays (one row per landmark).
"""

from __future__ import annotations

import math

import numpy as np

from neurosim.plugin import jit

from ..popcode import TWO_PI
from .fused import dot2

#: names of the entries of the ``consts`` array of :func:`sense`, in order
CONSTS = ("robot_radius", "prox_range", "reach", "compass_sd", "odometry_sd", "odour_lateral",
          "odour_forward", "odour_sigma", "odour_sd", "width", "height", "nest_x", "nest_y",
          "feeder_x", "feeder_y", "nest_touch", "feeder_touch", "max_range", "hue_sd",
          "colour_kappa", "fov")


#: angle (rad) by which a landmark's or an edge's extent is widened to choose the pixels to test:
#: 1e4 times the largest rounding error of a test at the bounds the kernel checks
_MARGIN = 1e-6


def work_shape(landmarks: int, edges: int, rays: int, channels: int) -> tuple[int, int]:
    """Shape of the ``work`` array of :func:`sense`.

    For ``M`` landmarks, ``S`` edges, ``N`` rays (pixels and proximity rays) and ``K`` hue
    channels.
    """
    return 14 + landmarks, max(landmarks, edges, rays, channels)


@jit
def rotate_rays(local, c, s, fused, out):
    """World directions ``[[c, -s], [s, c]] @ local`` of egocentric rays ``(2, N)`` into ``out``."""
    for j in range(local.shape[1]):
        lx = local[0, j]
        ly = local[1, j]
        out[0, j] = dot2(c, lx, -s, ly, fused)
        out[1, j] = dot2(s, lx, c, ly, fused)


@jit
def _block_sum(a, lo, n):
    # numpy's pairwise sum of a block of n <= 128: eight running sums, then the rest
    if n < 8:
        res = -0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - n % 8:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@jit
def pairwise_sum(a, lo, n):
    """Sum ``a[lo:lo + n]`` in numpy's pairwise order (hence with numpy's rounding).

    Beyond 128 elements numpy sums the two halves (the first rounded down to a multiple of 8)
    recursively; the same tree is walked here with a stack (numba caches no recursion), the
    one allocation of the sensors, and only for more than 128 hue channels.
    """
    if n <= 128:
        return _block_sum(a, lo, n)
    los = np.empty(64, np.int64)
    ns = np.empty(64, np.int64)
    left = np.empty(64)
    right_pending = np.zeros(64, np.bool_)
    depth = 0
    los[0] = lo
    ns[0] = n
    while True:
        m = ns[depth]
        if m > 128:  # descend into the left half
            half = m // 2 - (m // 2) % 8
            los[depth + 1] = los[depth]
            ns[depth + 1] = half
            right_pending[depth + 1] = False
            depth += 1
            continue
        val = _block_sum(a, los[depth], m)
        depth -= 1
        while depth >= 0 and right_pending[depth]:  # both halves done: left + right
            val = left[depth] + val
            depth -= 1
        if depth < 0:
            return val
        left[depth] = val  # the left half is done: the right one next
        right_pending[depth] = True
        half = ns[depth] // 2 - (ns[depth] // 2) % 8
        los[depth + 1] = los[depth] + half
        ns[depth + 1] = ns[depth] - half
        right_pending[depth + 1] = False
        depth += 1


@jit
def colour_map(landmark, hue, sector, sectors, chan, kappa, c, out):
    """:func:`~synthant.sensors.colour.camera_colour` into ``out``; ``c`` is ``(K,)`` scratch.

    ``chan`` holds the channel centres ``arange(K) / K`` (turns).
    """
    out[:] = 0.0
    channels = chan.shape[0]
    last = math.nan  # the hue whose tuning c holds: a landmark's pixels share one hue
    for p in range(landmark.shape[0]):
        if landmark[p] == 0.0:
            continue
        h = hue[p]
        if h != last:
            for k in range(channels):
                c[k] = math.exp((math.cos((h - chan[k]) * TWO_PI) - 1.0) * kappa)
            total = pairwise_sum(c, 0, channels)
            for k in range(channels):
                c[k] /= total
            last = h
        base = sector[p]
        for k in range(channels):
            out[k * sectors + base] += c[k]


@jit
def _box_exit(p, inv, size):
    # the slab method of box_depth along one axis: np.fmax ignores the nan of 0 * inf
    a = (-p) * inv
    b = (size - p) * inv
    if a != a:
        return b
    if b != b:
        return a
    return a if a >= b else b


@jit
def _inverse(u):
    # 1 / u with numpy's infinities for u = +-0 (Python would raise)
    if u == 0.0:
        return math.copysign(math.inf, u)
    return 1.0 / u


@jit
def sense(x0, y0, th0, x, y, th, noise, local, n_pix, lm, hue_col, seg, sector, sectors, chan,
          phi, consts, fused_rot, fused_lm, fused_seg, work, pose, proximity, cam_lm, cam_hue,
          cam_occ, colour, compass, odometry, odometry_code, odour, contact):
    """Every sensor port at pose ``(x, y, th)`` after a move from ``(x0, y0, th0)``.

    The compiled counterpart of the arena's numpy sensing: the camera (pixels ``0 ..
    n_pix - 1`` of ``local``) and the proximity rays (the rest) in one pass over landmarks and
    edges, then the colour map, compass, odometry, odour and contact. ``noise`` is the tick's
    row of standard-normal draws (columns as the arena's); ``fused_*`` say how numpy rounds the
    ray rotation, the landmark and the edge projections (:mod:`~synthant.sensors.fused`).
    """
    r = consts[0]
    prox_range = consts[1]
    reach = consts[2]
    width = consts[9]
    height = consts[10]
    max_range = consts[17]
    hue_sd = consts[18]
    pose[0] = x
    pose[1] = y
    pose[2] = math.pi - (math.pi - th) % TWO_PI

    c = math.cos(th)
    s = math.sin(th)
    rotate_rays(local, c, s, fused_rot, work[:2])
    n_lm = lm.shape[1]
    n_seg = seg.shape[1]
    for m in range(n_lm):
        rx = lm[0, m] - x
        ry = lm[1, m] - y
        k = (rx * rx + ry * ry) - lm[2, m]
        work[2, m] = rx
        work[3, m] = ry
        work[4, m] = math.sqrt(k if k > 0.0 else 0.0)
        work[5, m] = k
        work[6, m] = (lm[3, m] + hue_sd * noise[hue_col[m]]) % 1.0
    for q in range(n_seg):
        work[7, q] = seg[2, q] + y
        work[8, q] = seg[3, q] + (-x)
        work[9, q] = seg[4, q] - (x * seg[6, q] - y * seg[5, q])

    # the camera: the nearest landmark key and edge depth per pixel. Each landmark and each
    # front-facing edge is tested only on the pixels of its angular extent widened by
    # _MARGIN, far beyond rounding: every other pixel's test is false, as a full scan finds.
    fov = consts[20]
    for j in range(n_pix):
        work[11, j] = math.inf
        work[12, j] = 0.0
        work[13, j] = math.inf
    for m in range(n_lm):
        rx = work[2, m]
        ry = work[3, m]
        d2 = rx * rx + ry * ry
        half = -1.0  # a full scan: from inside, or for a landmark too small to bound safely
        centre = 0.0
        if work[5, m] > 0.0 and lm[2, m] >= 1e-12 * d2:
            half = math.asin(math.sqrt(lm[2, m] / d2)) + _MARGIN
            centre = math.atan2(ry, rx)
        win = _window(centre, half, th, fov, n_pix)
        for w in range(3):
            for j in range(win[2 * w], win[2 * w + 1] + 1):
                key = dot2(rx, work[0, j], ry, work[1, j], fused_lm)
                if key >= work[4, m]:
                    if key < work[11, j]:
                        work[11, j] = key
                        work[12, j] = work[6, m]
                    elif key == work[11, j]:  # a tie: numpy's matrix product sums the hues
                        work[12, j] += work[6, m]
    for q in range(n_seg):
        axe = work[9, q]
        if not axe < 0.0:  # a back face: never hit
            continue
        ax = seg[7, q] - x
        ay = seg[8, q] - y
        bx = seg[9, q] - x
        by = seg[10, q] - y
        half = -1.0  # a full scan: from near an end point, or nearly along the edge's line
        centre = 0.0
        if min(ax * ax + ay * ay, bx * bx + by * by) >= 1e-6:
            alpha = math.atan2(ay, ax)
            delta = math.atan2(by, bx) - alpha
            delta -= TWO_PI * math.floor((delta + math.pi) / TWO_PI)
            if abs(delta) < math.pi - 1e-3:
                half = 0.5 * abs(delta) + _MARGIN
                centre = alpha + 0.5 * delta
        win = _window(centre, half, th, fov, n_pix)
        for w in range(3):
            for j in range(win[2 * w], win[2 * w + 1] + 1):
                t = _edge_hit(work[0, j], work[1, j], seg, work, q, fused_seg)
                if t < work[13, j]:
                    work[13, j] = t
    limited = max_range < math.inf
    for j in range(n_pix):
        tl = work[11, j]
        to = work[13, j]
        seen = 1.0 if tl < to else 0.0
        obstacle = n_seg > 0 and to < tl
        if limited:
            obstacle = obstacle and to <= max_range
            if not tl <= max_range:
                seen = 0.0
        cam_lm[j] = seen
        cam_hue[j] = work[12, j] * seen
        cam_occ[j] = (seen + 1.0) if obstacle else seen
    colour_map(cam_lm, cam_hue, sector, sectors, chan, consts[19], work[10], colour)

    # proximity: walls when near one, obstacle edges, landmarks when one is within reach
    near_wall = min(x, width - x, y, height - y) < r + prox_range
    key_min = math.inf
    n_rays = local.shape[1] - n_pix
    for jj in range(n_rays):
        ux = work[0, n_pix + jj]
        uy = work[1, n_pix + jj]
        for m in range(n_lm):
            key = dot2(work[2, m], ux, work[3, m], uy, fused_lm)
            if key < work[4, m]:
                key = math.inf
            work[14 + m, jj] = key
            if key < key_min:
                key_min = key
    gain = 1.0 / prox_range
    for jj in range(n_rays):
        ux = work[0, n_pix + jj]
        uy = work[1, n_pix + jj]
        near = math.inf
        if near_wall:
            tx = _box_exit(x, _inverse(ux), width)
            ty = _box_exit(y, _inverse(uy), height)
            near = tx if tx < ty else ty
        if n_seg > 0:
            to = _edge_depth(ux, uy, seg, work, fused_seg)
            if to < near:
                near = to
        if key_min < reach:
            for m in range(n_lm):
                key = work[14 + m, jj]
                if key < math.inf:
                    disc = key * key - work[5, m]
                    t = key - math.sqrt(disc if disc > 0.0 else 0.0)
                    if t < near:
                        near = t
        v = ((r + prox_range) - near) * gain
        v = v if v > 0.0 else 0.0
        proximity[jj] = v if v < 1.0 else 1.0

    # compass, odometry, odour, contact
    theta_c = th + consts[3] * noise[2]
    heading_mid = 0.5 * (th0 + th)
    ds = ((x - x0) * math.cos(heading_mid) + (y - y0) * math.sin(heading_mid)) * (
        1.0 + consts[4] * noise[3])
    for j in range(compass.shape[0]):
        code = math.cos(theta_c - phi[j]) * 0.5 + 0.5
        compass[j] = code
        odometry_code[j] = code * ds
    odometry[0] = ds
    odometry[1] = theta_c % TWO_PI
    lateral = consts[5]
    forward = consts[6]
    sigma = consts[7]
    cx = x + forward * c - consts[13]
    cy = y + forward * s - consts[14]
    k = -0.5 / (sigma * sigma)
    lx = cx - lateral * s
    ly = cy + lateral * c
    rx = cx + lateral * s
    ry = cy - lateral * c
    left = math.exp(k * (lx * lx + ly * ly)) + consts[8] * noise[4]
    right = math.exp(k * (rx * rx + ry * ry)) + consts[8] * noise[5]
    odour[0] = left if left > 0.0 else 0.0
    odour[1] = right if right > 0.0 else 0.0
    dx = x - consts[11]
    dy = y - consts[12]
    contact[0] = 1.0 if dx * dx + dy * dy <= consts[15] else 0.0
    dx = x - consts[13]
    dy = y - consts[14]
    contact[1] = 1.0 if dx * dx + dy * dy <= consts[16] else 0.0


@jit
def _edge_hit(ux, uy, seg, work, q, fused):
    # depth of the ray (ux, uy) to the front face of edge q, inf if it misses
    # (ray_segment_depth's test)
    den = dot2(seg[0, q], ux, seg[1, q], uy, fused)
    lam = dot2(work[7, q], ux, work[8, q], uy, fused)
    axe = work[9, q]
    if den < 0.0 and lam <= 0.0 and lam >= den and axe < 0.0:
        return axe / den
    return math.inf


@jit
def _edge_depth(ux, uy, seg, work, fused):
    # nearest front-face hit of the ray (ux, uy) on all edges
    to = math.inf
    for q in range(seg.shape[1]):
        if work[9, q] < 0.0:
            t = _edge_hit(ux, uy, seg, work, q, fused)
            if t < to:
                to = t
    return to


@jit
def _window(centre, half, th, fov, n_pix):
    """Pixel index ranges ``(lo, hi)`` x 3 of the directions within ``half`` of ``centre``.

    ``centre`` is allocentric, the heading ``th``; the three ranges are the interval and its
    copies a turn either side (the pixels' angles lie within one turn), each clipped to the
    pixels and empty when ``lo > hi``. ``half < 0`` gives all pixels (a full scan).
    """
    if half < 0.0:
        return 0, n_pix - 1, 0, -1, 0, -1
    e = centre - th
    e -= TWO_PI * math.floor((e + math.pi) / TWO_PI)
    scale = n_pix / fov
    start = 0.5 * fov
    lo0 = max(0, math.ceil((e - half - TWO_PI + start) * scale - 0.5))
    hi0 = min(n_pix - 1, math.floor((e + half - TWO_PI + start) * scale - 0.5))
    lo1 = max(0, math.ceil((e - half + start) * scale - 0.5))
    hi1 = min(n_pix - 1, math.floor((e + half + start) * scale - 0.5))
    lo2 = max(0, math.ceil((e - half + TWO_PI + start) * scale - 0.5))
    hi2 = min(n_pix - 1, math.floor((e + half + TWO_PI + start) * scale - 0.5))
    return lo0, hi0, lo1, hi1, lo2, hi2
