"""Cell sets (docs/iqr.md §4.3, ``ClsTopologyRect::getPoints4Rect`` / ``getPoints4Ellipse``).

The integer cells of IQR's rectangle and ellipse around real-valued centres, vectorised over
all centres at once, and the membership tests the window arborizations subtract with. Used by
the arborizations and by ``mapped``'s ``all`` mode.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["ellipse_cells", "in_ellipse", "in_rect", "rect_cells"]


def _ranges(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Expand integer ranges [lo, hi] into (owner, value), owner-major, ascending values."""
    n = np.maximum(hi - lo + 1, 0).astype(np.int64)
    owner = np.repeat(np.arange(len(n), dtype=np.int64), n)
    start = np.cumsum(n) - n
    k = np.arange(owner.size, dtype=np.int64) - start[owner]
    return owner, lo.astype(np.int64)[owner] + k


def rect_cells(
    cx: npt.ArrayLike, cy: npt.ArrayLike, width: float, height: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integer cells of IQR's rectangle around each centre.

    Parameters
    ----------
    cx, cy : array_like of float, shape (P,)
        Centres (real lattice coordinates).
    width, height : float
        Rectangle size (the same for every centre).

    Returns
    -------
    pair, x, y : numpy.ndarray of int64
        For each centre in order, the cells x ∈ [⌈c_x - w/2⌉, ⌊c_x + w/2⌋] and
        y ∈ [⌈c_y - h/2⌉, ⌊c_y + h/2⌋], **x outermost** (IQR's loop order). Unbounded: the
        caller filters. 1×1 at an integer centre is 1 cell, at a half-integer centre 2 per
        axis; an even w at an integer centre spans w + 1 cells; w = 0 gives 1 cell at an
        integer centre and none otherwise.
    """
    cx = np.asarray(cx, dtype=np.float64)
    cy = np.asarray(cy, dtype=np.float64)
    # ``-w/2 + c`` as IQR writes it (identical in IEEE arithmetic to ``c - w/2``).
    xlo, xhi = np.ceil(-width / 2.0 + cx), np.floor(width / 2.0 + cx)
    ylo, yhi = np.ceil(-height / 2.0 + cy), np.floor(height / 2.0 + cy)
    col, x = _ranges(xlo, xhi)
    pair, y = _ranges(ylo[col], yhi[col])
    return col[pair], x[pair], y


def ellipse_cells(
    cx: npt.ArrayLike, cy: npt.ArrayLike, width: float, height: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integer cells of IQR's ellipse around each centre.

    Parameters
    ----------
    cx, cy : array_like of float, shape (P,)
        Centres.
    width, height : float
        Ellipse size, a = w/2, b = h/2.

    Returns
    -------
    pair, x, y : numpy.ndarray of int64
        For each integer x of the rectangle's x-range [x_lo, x_hi], with
        ξ = x - x_lo - (x_hi - x_lo)/2 (the offset from the middle of the *integer* range,
        not from c_x) and η = √(b² - ξ²·b²/a²), the cells y ∈ [⌈c_y - η⌉, ⌊c_y + η⌋];
        x outermost. 3×3 gives 9 cells, 5×5 21, 2×2 at an integer centre a cross of 5;
        w = 0 gives no cells (IQR computes 0/0 = NaN there).
    """
    cx = np.asarray(cx, dtype=np.float64)
    cy = np.asarray(cy, dtype=np.float64)
    xlo, xhi = np.ceil(-width / 2.0 + cx), np.floor(width / 2.0 + cx)
    col, x = _ranges(xlo, xhi)
    eta = _eta(x.astype(np.float64), xlo[col], xhi[col], width, height)
    valid = ~np.isnan(eta)
    cyc = cy[col]
    ylo = np.where(valid, np.ceil(-eta + cyc), 0.0)
    yhi = np.where(valid, np.floor(eta + cyc), -1.0)
    pair, y = _ranges(ylo, yhi)
    return col[pair], x[pair], y


def _eta(
    x: np.ndarray, xlo: np.ndarray, xhi: np.ndarray, width: float, height: float
) -> np.ndarray:
    """IQR's half-height of the ellipse column at x, NaN where IQR gets NaN."""
    a, b = width / 2.0, height / 2.0
    xi = x - xlo - (xhi - xlo) / 2.0
    with np.errstate(invalid="ignore", divide="ignore"):
        # pow(fb,2) - (pow(fxx,2)*pow(fb,2)) / pow(fa,2), in IQR's operation order.
        return np.sqrt(b * b - (xi * xi) * (b * b) / (a * a))


def in_rect(
    pair: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    cx: np.ndarray,
    cy: np.ndarray,
    width: float,
    height: float,
) -> np.ndarray:
    """Whether each cell lies in the rectangle of its pair (for window differences)."""
    c_x, c_y = cx[pair], cy[pair]
    return (
        (x >= np.ceil(-width / 2.0 + c_x))
        & (x <= np.floor(width / 2.0 + c_x))
        & (y >= np.ceil(-height / 2.0 + c_y))
        & (y <= np.floor(height / 2.0 + c_y))
    )


def in_ellipse(
    pair: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    cx: np.ndarray,
    cy: np.ndarray,
    width: float,
    height: float,
) -> np.ndarray:
    """Whether each cell lies in the ellipse of its pair (NaN columns hold none)."""
    c_x, c_y = cx[pair], cy[pair]
    xlo, xhi = np.ceil(-width / 2.0 + c_x), np.floor(width / 2.0 + c_x)
    eta = _eta(x.astype(np.float64), xlo, xhi, width, height)
    with np.errstate(invalid="ignore"):
        # Comparisons with NaN are False, which is IQR's empty column.
        return (x >= xlo) & (x <= xhi) & (y >= np.ceil(-eta + c_y)) & (y <= np.floor(eta + c_y))
