"""The retinotopic colour map: camera pixels grouped into sectors, hue tuning summed per sector.

The hue channels are :func:`synthant.popcode.von_mises_code`'s.
"""

from __future__ import annotations

import numpy as np

from ..popcode import von_mises_code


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
