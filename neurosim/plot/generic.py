"""The engine's generic plot kinds: ``time`` and ``space`` (IQR's time and space plots).

``time``
    IQR time plot: one panel per group, the group mean (with its min-max band) of a state over
    time, or per-cell lines (``--cells 0 5``) or a (cell x time) image (``--cells``); episode
    starts are dashed vertical lines.
``space``
    IQR space plot: a group's state as an image in its ``[width, height]`` lattice (cell
    (1, 1) top left), at ``--tick T`` (default: the last recorded tick) or averaged over
    ``--ticks A:B``; one panel per group.
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ConfigError
from ..trace import Trace
from .kinds import new_figure, plot_kind, plot_option
from .selection import parse_ticks, row_slice

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["space_plot", "time_plot"]

_CELLS_OPTIONS = (
    plot_option("--groups", "groups to plot, one panel each (default: every recorded group)",
           nargs="+", metavar="GROUP"),
    plot_option("--state", "state to plot [act]", default="act"),
    plot_option("--ticks", "ticks A <= tick < B (either end may be left out; A:B:S keeps every "
                      "S-th row); space: average over them", metavar="A:B"),
)
CELLS = plot_option("--cells", "lines of these cell indices (0-based); without indices, a "
                          "(cell x time) image of every cell", nargs="*", type=int,
               metavar="CELL")
TICK = plot_option("--tick", "the recorded tick to show (default: the last one)", type=int,
              metavar="T")
#: the colour scale of image plots (density plots of plugins may declare them too)
_SCALE = (
    plot_option("--vmin", "lower end of the colour scale", type=float),
    plot_option("--vmax", "upper end of the colour scale", type=float),
)


# ------------------------------------------------------------------------------ helpers


def _groups(trace: Trace, args: argparse.Namespace) -> list[str]:
    groups = trace.groups  # walks the file's group tree: read it once
    names = list(args.groups) if args.groups else sorted(groups)
    if not names:
        raise ConfigError("the trace records no groups", key="--groups")
    for name in names:  # fail on a missing group/state before drawing anything
        if name not in groups or args.state not in groups[name]:
            trace.group(name, args.state, slice(0, 0))  # raises the Trace's ConfigError
    return names


def _rows(trace: Trace, args: argparse.Namespace) -> tuple[slice | None, np.ndarray]:
    """Return the ``--ticks`` slice and the ticks of the rows it selects (at least one)."""
    ticks = trace.ticks
    if len(ticks) == 0:
        raise ConfigError("the trace has no recorded rows", key=None)
    sel = parse_ticks(args.ticks)
    chosen = ticks if sel is None else ticks[row_slice(ticks, sel)]
    if len(chosen) == 0:
        raise ConfigError(f"no recorded tick in {args.ticks!r} (recorded: ticks "
                          f"{ticks[0]}..{ticks[-1]})", key="--ticks")
    return sel, chosen


def _title(fig: Figure, trace: Trace, args: argparse.Namespace, what: str) -> None:
    name = trace.attrs.get("system_name", trace.path.stem)
    fig.suptitle(args.title or f"{name}: {what}")


def _label(trace: Trace, group: str, state: str) -> tuple[str, list[int]]:
    a = trace.dataset_attrs(f"groups/{group}/{state}")
    shape = [int(v) for v in a.get("shape", [])]
    bits = [str(a["neuron_type"])] if "neuron_type" in a else []
    bits += ["\u00d7".join(str(v) for v in shape)] if shape else []
    return (f"{group} ({', '.join(bits)})" if bits else group), shape


# ------------------------------------------------------------------------------ time


@plot_kind("time", *_CELLS_OPTIONS, CELLS, *_SCALE)
def time_plot(trace: Trace, args: argparse.Namespace) -> Figure:
    """IQR time plot: a state of each chosen group against time, one panel per group.

    Parameters
    ----------
    trace : Trace
        The trace.
    args : argparse.Namespace
        ``groups``, ``state``, ``ticks``, ``cells`` (``None``: mean and min-max band; ``[]``:
        a (cell x time) image; indices: one line per cell), ``vmin``/``vmax`` (image), ``title``.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; episode starts are dashed grey vertical lines.
    """
    names = _groups(trace, args)
    sel, ticks = _rows(trace, args)
    dt = trace.dt
    t = ticks * dt
    starts = [e["start_tick"] * dt for e in trace.episodes if ticks[0] < e["start_tick"]
              <= ticks[-1]]
    image = args.cells is not None and len(args.cells) == 0
    fig = new_figure((8.0, 0.6 + 2.0 * len(names)))
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    for ax, name in zip(axes, names, strict=True):
        data = trace.group(name, args.state, sel)
        label, _ = _label(trace, name, args.state)
        n_cells = data.shape[1]
        if image:
            half = 0.5 * dt * (ticks[1] - ticks[0]) if len(ticks) > 1 else 0.5 * dt
            im = ax.imshow(data.T, aspect="auto", origin="lower", interpolation="nearest",
                           extent=(t[0] - half, t[-1] + half, -0.5, n_cells - 0.5),
                           vmin=args.vmin, vmax=args.vmax, cmap="viridis")
            fig.colorbar(im, ax=ax, label=args.state, pad=0.01)
            ax.set_ylabel(f"{name}\ncell")
        elif args.cells:
            bad = [c for c in args.cells if not 0 <= c < n_cells]
            if bad:
                raise ConfigError(f"group {name!r} has cells 0..{n_cells - 1}, not {bad}",
                                  key="--cells")
            for c in args.cells:
                ax.plot(t, data[:, c], lw=1.0, label=f"cell {c}")
            ax.legend(loc="upper right", fontsize="small", ncol=min(4, len(args.cells)))
            ax.set_ylabel(f"{name}\n{args.state}")
        else:
            ax.plot(t, data.mean(axis=1), color="C0", lw=1.2, label="mean")
            if n_cells > 1:
                ax.fill_between(t, data.min(axis=1), data.max(axis=1), color="C0", alpha=0.2,
                                lw=0, label="min\u2013max")
                ax.legend(loc="upper right", fontsize="small")
            ax.set_ylabel(f"{name}\n{args.state}")
        for s in starts:
            ax.axvline(s, color="0.45", ls="--", lw=0.8, zorder=0)
        ax.set_title(label, loc="left", fontsize="medium")
        if len(t) > 1 and not image:
            ax.set_xlim(t[0], t[-1])
    axes[-1].set_xlabel("time (s)")
    what = "cells" if image else ("selected cells" if args.cells else "group mean")
    _title(fig, trace, args, f"{args.state} over time ({what})")
    return fig


# ------------------------------------------------------------------------------ space


def _lattice(row: np.ndarray, shape: list[int]) -> np.ndarray:
    """Reshape a flat state row to a (height, width) image, row-major, (1, 1) top left."""
    if len(shape) == 2 and shape[0] * shape[1] == row.size:
        w, h = shape
        return row.reshape(h, w)
    return row.reshape(1, -1)  # sparse topology or no shape: one row of cells


@plot_kind("space", *_CELLS_OPTIONS, TICK, *_SCALE)
def space_plot(trace: Trace, args: argparse.Namespace) -> Figure:
    """IQR space plot: each chosen group's state as an image in its lattice shape.

    Parameters
    ----------
    trace : Trace
        The trace.
    args : argparse.Namespace
        ``groups``, ``state``, ``tick`` (a recorded tick; default the last) or ``ticks``
        (average over the rows in ``A:B``), ``vmin``/``vmax``, ``title``.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per group, lattice x to the right and y down (IQR's cell (1, 1) is top
        left), each with a colour bar.
    """
    if args.tick is not None and args.ticks is not None:
        raise ConfigError("give --tick T or --ticks A:B, not both", key="--tick")
    names = _groups(trace, args)
    all_ticks = trace.ticks
    if len(all_ticks) == 0:
        raise ConfigError("the trace has no recorded rows")
    if args.ticks is not None:
        sel, ticks = _rows(trace, args)
        what = (f"mean over ticks {ticks[0]}\u2013{ticks[-1]} ({len(ticks)} rows)")
    else:
        tick = int(all_ticks[-1]) if args.tick is None else int(args.tick)
        row = int(np.searchsorted(all_ticks, tick))
        if row >= len(all_ticks) or all_ticks[row] != tick:
            near = all_ticks[np.argmin(np.abs(all_ticks - tick))]
            raise ConfigError(f"tick {tick} was not recorded (recorded: {all_ticks[0]}.."
                              f"{all_ticks[-1]}; nearest: {near})", key="--tick")
        sel = slice(tick, tick + 1)
        what = f"tick {tick} (t = {tick * trace.dt:.3g} s)"
    images, labels = [], []
    for name in names:
        data = trace.group(name, args.state, sel)
        label, shape = _label(trace, name, args.state)
        images.append(_lattice(data.mean(axis=0), shape))
        labels.append(label)
    widest = max(im.shape[1] / im.shape[0] for im in images)
    strips = widest > 2  # long thin lattices (rings, 1-D maps): stack them in one column
    ncols = 1 if strips else min(len(names), 3)
    nrows = -(-len(names) // ncols)
    panel_w = 7.0 if strips else 4.2
    panel_h = max(1.9, 1.3 + panel_w / widest) if strips else 3.6
    fig = new_figure((panel_w * ncols, 0.5 + panel_h * nrows))
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    from matplotlib.ticker import MaxNLocator

    for ax, img, label in zip(axes, images, labels, strict=False):
        h, w = img.shape
        im = ax.imshow(img, origin="upper", interpolation="nearest", cmap="viridis",
                       extent=(0.5, w + 0.5, h + 0.5, 0.5), vmin=args.vmin, vmax=args.vmax)
        if strips:
            cb = fig.colorbar(im, ax=ax, label=args.state, orientation="horizontal",
                              shrink=0.5, aspect=30)
            cb.ax.xaxis.set_major_locator(MaxNLocator(5))
        else:
            fig.colorbar(im, ax=ax, label=args.state)
        ax.set_title(label, fontsize="medium")
        ax.set_xlabel("x")
        if h == 1:
            ax.set_yticks([1])
        else:
            ax.set_ylabel("y")
        _integer_ticks(ax)
    for ax in axes[len(images):]:
        ax.set_visible(False)
    _title(fig, trace, args, f"{args.state}, {what}")
    return fig


def _integer_ticks(ax: Any) -> None:
    """Put lattice axes' ticks on whole cells."""
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True, min_n_ticks=1))
    ax.yaxis.set_major_locator(MaxNLocator(integer=True, min_n_ticks=1))
