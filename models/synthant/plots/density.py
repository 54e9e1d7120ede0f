"""The ``density`` plot kind: where the robot spent its time, as a probability density."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from neurosim.plugin import ConfigError, Trace, new_figure, plot_kind, plot_option

from .arena import draw_arena, figure_size, removed_handle
from .episodes import EPISODE_OPTIONS, describe, load, set_title

__all__ = ["density", "density_grid"]

DEFAULT_SIGMA = 0.05  # m
DEFAULT_BINS = 100  # along the longer side


def density_grid(xy: np.ndarray, size: tuple[float, float], bins: int = DEFAULT_BINS,
                 sigma: float = DEFAULT_SIGMA) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smoothed occupancy as a probability density over the arena.

    Parameters
    ----------
    xy : numpy.ndarray
        ``(n, 2)`` positions, one per recorded tick (equal time weights; NaN rows ignored).
    size : (float, float)
        Arena width and height (m).
    bins : int
        Bins along the longer side; bins are square.
    sigma : float
        S.d. of the Gaussian smoothing (m); 0 for none. The walls reflect the kernel, so no
        probability leaks out of the arena.

    Returns
    -------
    density : numpy.ndarray
        ``(nx, ny)`` density (1/m²); ``density.sum() * dx * dy == 1``.
    xedges, ynedges : numpy.ndarray
        Bin edges (m).

    Raises
    ------
    ValueError
        If there is no finite position, ``bins < 1`` or ``sigma < 0``.
    """
    from scipy.ndimage import gaussian_filter

    if bins < 1:
        raise ValueError("bins must be at least 1")
    if sigma < 0:
        raise ValueError("sigma must be >= 0")
    w, h = size
    step = max(w, h) / bins
    nx, ny = max(1, round(w / step)), max(1, round(h / step))
    xedges, yedges = np.linspace(0.0, w, nx + 1), np.linspace(0.0, h, ny + 1)
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    xy = xy[np.isfinite(xy).all(axis=1)]
    if len(xy) == 0:
        raise ValueError("no finite positions")
    # Positions on or just outside a wall (the robot's centre never is) go to the edge bins.
    x = np.clip(xy[:, 0], 0.0, np.nextafter(w, 0.0))
    y = np.clip(xy[:, 1], 0.0, np.nextafter(h, 0.0))
    hist, _, _ = np.histogram2d(x, y, bins=(xedges, yedges))
    dx, dy = w / nx, h / ny
    if sigma > 0:
        hist = gaussian_filter(hist, sigma=(sigma / dx, sigma / dy), mode="reflect")
    return hist / (hist.sum() * dx * dy), xedges, yedges


@plot_kind("density", *EPISODE_OPTIONS,
           plot_option("--sigma", f"Gaussian smoothing s.d. in metres [{DEFAULT_SIGMA}]",
                       type=float, default=DEFAULT_SIGMA, metavar="M"),
           plot_option("--bins", f"bins along the longer side of the arena [{DEFAULT_BINS}]",
                       type=int, default=DEFAULT_BINS, metavar="N"),
           plot_option("--vmin", "lower end of the colour scale", type=float),
           plot_option("--vmax", "upper end of the colour scale", type=float))
def density(trace: Trace, args: argparse.Namespace) -> Any:
    """Occupancy heat map: probability density of the robot's position over the episodes.

    Parameters
    ----------
    trace : Trace
        A trace with a ``synthant.arena`` module.
    args : argparse.Namespace
        ``episodes``, ``module``, ``sigma`` (m, default 0.05), ``bins`` (default 100 along the
        longer side), ``vmin``/``vmax``, ``title``.

    Returns
    -------
    matplotlib.figure.Figure
        The density (1/m²) as an image with the arena drawn over it.
    """
    sigma, bins = float(args.sigma), int(args.bins)
    if sigma < 0:
        raise ConfigError(f"--sigma must be >= 0 (metres), not {sigma}", key="--sigma")
    if bins < 1:
        raise ConfigError(f"--bins must be at least 1, not {bins}", key="--bins")
    geom, paths, landmarks = load(trace, args)
    xy = np.concatenate([p[:, :2] for p in paths.values()])
    try:
        dens, xe, ye = density_grid(xy, geom.size, bins=bins, sigma=sigma)
    except ValueError as e:
        raise ConfigError(f"cannot compute a density: {e}") from None
    fig = new_figure(figure_size(geom, right=1.3, below=0.4))
    ax = fig.add_subplot()
    im = ax.imshow(dens.T, origin="lower", extent=(xe[0], xe[-1], ye[0], ye[-1]),
                   cmap="magma", interpolation="nearest", zorder=1,
                   vmin=args.vmin, vmax=args.vmax)
    draw_arena(ax, geom, landmarks, on_image=True)
    fig.colorbar(im, ax=ax, label="probability density (1/m\u00b2)", shrink=0.8, pad=0.02)
    removed = removed_handle(landmarks)
    if removed:
        fig.legend(handles=removed, loc="outside lower center", fontsize="small",
                   frameon=False)
    chosen = list(paths)
    smooth = f"\u03c3 = {sigma * 100:g} cm" if sigma > 0 else "unsmoothed"
    set_title(fig, trace, args, f"occupancy, {describe(chosen)} ({len(xy)} positions, "
                                f"{smooth})")
    return fig
