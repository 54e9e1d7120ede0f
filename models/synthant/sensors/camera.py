"""The panoramic camera: pixel directions and the occluded image of landmarks and obstacles.

The image is computed analytically, not by casting rays through pymunk: one vectorised pass over
all landmark circles and obstacle edges per tick (:mod:`synthant.sensors.rays`), each pixel
showing the nearest surface along its centre ray.
"""

from __future__ import annotations

import numpy as np

from ..popcode import TWO_PI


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
