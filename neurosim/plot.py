"""Plots of a trace: ``neurosim plot TRACE.h5 --kind KIND`` (DESIGN §6, style §3.5).

A plot kind is a function ``f(trace, args) -> matplotlib.figure.Figure`` registered in
:data:`PLOTS`; ``args`` is the parsed command line (an :class:`argparse.Namespace`, see
:func:`default_args`). The engine's kinds are generic:

``time``
    IQR time plot: one panel per group, the group mean (with its min-max band) of a state over
    time, or per-cell lines (``--cells 0 5``) or a (cell x time) image (``--cells``); episode
    starts are dashed vertical lines.
``space``
    IQR space plot: a group's state as an image in its ``[width, height]`` lattice (cell
    (1, 1) top left), at ``--tick T`` (default: the last recorded tick) or averaged over
    ``--ticks A:B``; one panel per group.

Plugins add their own kinds (e.g. ``synthant`` adds ``trajectory`` and ``density``); the
plugins a trace's system used are loaded before the kind is looked up.

Figures are made with :class:`matplotlib.figure.Figure`, not pyplot, so nothing here needs a
display or a GUI backend, and a figure is freed when it is no longer referenced. matplotlib is
imported only when a plot is made (it is the optional ``plot`` extra).
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import ConfigError
from .trace import Trace
from .types.registry import Registry

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = [
    "PLOTS",
    "add_parser",
    "cmd_plot",
    "default_args",
    "episode_rows",
    "figure",
    "load_trace_plugins",
    "new_figure",
    "parse_ticks",
    "select_episodes",
]

log = logging.getLogger("neurosim")

#: Plot kinds by name: ``f(trace, args) -> Figure``.
PLOTS: Registry[Callable[[Trace, argparse.Namespace], Any]] = Registry("plot kind")

INSTALL_HINT = "plotting needs matplotlib: pip install 'neurosim[plot]'"

EPILOG = """examples:
  neurosim plot traces/wta_ring.h5 --kind time --groups ring pool
  neurosim plot traces/wta_ring.h5 --kind time --groups ring --cells      # cell x time image
  neurosim plot traces/wta_ring.h5 --kind time --groups ring --cells 6 7 8 --ticks 0:100
  neurosim plot traces/wta_ring.h5 --kind space --groups ring --tick 150
  neurosim plot traces/wta_ring.h5 --kind space --groups ring --ticks 100:300 -o ring.svg
  neurosim plot traces/ant.h5 --kind trajectory --episodes 0:5
  neurosim plot traces/ant.h5 --kind density --episodes 10: --sigma 0.05

The output format follows the suffix of -o (png, svg, pdf ...).
"""


# ------------------------------------------------------------------------------ matplotlib


def _matplotlib() -> Any:
    """Import matplotlib, or raise the ConfigError that says how to install it."""
    try:
        import matplotlib
    except ImportError as e:
        raise ConfigError(INSTALL_HINT) from e
    return matplotlib


def new_figure(figsize: tuple[float, float]) -> Figure:
    """Make a figure without pyplot (no display, no backend state; freed when unreferenced).

    Parameters
    ----------
    figsize : (float, float)
        Width and height in inches.

    Returns
    -------
    matplotlib.figure.Figure
        A figure with the constrained layout engine.
    """
    _matplotlib()
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, layout="constrained")


# ------------------------------------------------------------------------------ options


def _add_options(p: argparse.ArgumentParser) -> None:
    """Add the options of every kind (the namespace each plot function receives)."""
    p.add_argument("-o", "--output", metavar="FIG.png",
                   help="output file (default: <trace stem>_<kind>.png next to the trace)")
    p.add_argument("--dpi", type=int, default=120, help="resolution of raster output [120]")
    p.add_argument("--title", help="figure title (default: system name and what is shown)")

    g = p.add_argument_group("time and space plots")
    g.add_argument("--groups", nargs="+", metavar="GROUP",
                   help="groups to plot, one panel each (default: every recorded group)")
    g.add_argument("--state", default="act", help="state to plot [act]")
    g.add_argument("--ticks", metavar="A:B",
                   help="ticks A <= tick < B (either end may be left out; A:B:S keeps every "
                        "S-th row); space: average over them")
    g.add_argument("--tick", type=int, metavar="T",
                   help="space: the recorded tick to show (default: the last one)")
    g.add_argument("--cells", nargs="*", type=int, metavar="CELL",
                   help="time: lines of these cell indices (0-based); without indices, a "
                        "(cell x time) image of every cell")
    g.add_argument("--vmin", type=float, help="lower end of the colour scale")
    g.add_argument("--vmax", type=float, help="upper end of the colour scale")

    g = p.add_argument_group("episode plots (plugins, e.g. trajectory, density)")
    g.add_argument("--episodes", metavar="A:B|I,J,...",
                   help="episode indices: a range A:B (B excluded; ends optional, negative "
                        "counts from the last) or a list 0,3,7 (default: all)")
    g.add_argument("--module", metavar="PROCESS",
                   help="the module (process name) whose data to plot (default: the first "
                        "that fits the kind)")
    g.add_argument("--sigma", type=float, metavar="M",
                   help="density: Gaussian smoothing s.d. in metres [0.05]")
    g.add_argument("--bins", type=int, metavar="N",
                   help="density: bins along the longer side of the arena [100]")
    g.add_argument("--color", choices=["episode", "time"], default="episode",
                   help="trajectory: colour paths by episode or by time in the episode "
                        "[episode]")


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``plot`` subcommand to ``neurosim``'s subparsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``ArgumentParser.add_subparsers`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The ``plot`` parser.
    """
    p = subparsers.add_parser(
        "plot", help="plot a trace to PNG/SVG (time, space, trajectory, density, ...)",
        description="Plot a trace. Kinds: time and space (any trace), plus those of the "
                    "plugins the trace's system used (synthant: trajectory, density).",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("trace", help="HDF5 trace file")
    p.add_argument("--kind", required=True, metavar="KIND",
                   help="plot kind: time, space, trajectory, density, ...")
    _add_options(p)
    return p


def default_args(**options: Any) -> argparse.Namespace:
    """Return the options namespace with every default, updated with ``options``.

    Parameters
    ----------
    **options
        Option values by destination name, e.g. ``groups=["ring"], ticks="0:100"``.

    Returns
    -------
    argparse.Namespace
        What a plot function expects as ``args``.

    Raises
    ------
    TypeError
        If an option name is not one of the plot options.
    """
    p = argparse.ArgumentParser(add_help=False)
    _add_options(p)
    ns = p.parse_args([])
    unknown = set(options) - set(vars(ns))
    if unknown:
        raise TypeError(f"unknown plot option(s) {sorted(unknown)}; known: {sorted(vars(ns))}")
    for key, value in options.items():
        setattr(ns, key, value)
    return ns


def _int_or_none(text: str, opt: str, spec: str) -> int | None:
    text = text.strip()
    if not text:
        return None
    try:
        return int(text)
    except ValueError:
        raise ConfigError(f"{spec!r} is not a range of integers (A:B)", key=opt) from None


def parse_ticks(spec: str | None, opt: str = "--ticks") -> slice | None:
    """Parse ``A:B`` or ``A:B:S`` (ends optional) into a slice of tick numbers.

    Parameters
    ----------
    spec : str or None
        The option value; ``None`` selects every tick.
    opt : str
        The option's name, for messages.

    Returns
    -------
    slice or None
        ``slice(A, B, S)`` (``A <= tick < B``, every ``S``-th row), or ``None``.

    Raises
    ------
    neurosim.errors.ConfigError
        If ``spec`` is not of that form or ``S`` is not positive.
    """
    if spec is None:
        return None
    parts = str(spec).split(":")
    if len(parts) not in (2, 3):
        raise ConfigError(f"{spec!r} is not a range A:B (or A:B:S)", key=opt)
    start, stop, *step = (_int_or_none(x, opt, spec) for x in parts)
    step = step[0] if step else None
    if step is not None and step < 1:
        raise ConfigError(f"the step of {spec!r} must be a positive number of rows", key=opt)
    return slice(start, stop, step)


def select_episodes(spec: str | None, available: Sequence[int], opt: str = "--episodes"
                    ) -> list[int]:
    """Resolve ``--episodes`` against the episode indices a trace holds.

    Parameters
    ----------
    spec : str or None
        ``None`` (all), ``"A:B"`` (``A <= index < B``; either end may be left out; negative
        ends count from the end like Python slices), ``"I"`` or ``"I,J,..."`` (negative ``I``
        counts from the last episode).
    available : sequence of int
        The episode indices in the trace, in order.
    opt : str
        The option's name, for messages.

    Returns
    -------
    list of int
        The chosen episode indices, in trace order (lists keep their order, duplicates
        dropped).

    Raises
    ------
    neurosim.errors.ConfigError
        If nothing is selected, an index is not in the trace, or ``spec`` does not parse.
    """
    avail = [int(i) for i in available]
    if not avail:
        raise ConfigError("the trace has no episodes", key=opt)
    have = f"the trace has episodes {avail[0]}..{avail[-1]}"
    if spec is None:
        return avail
    spec = str(spec).strip()
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 2:
            raise ConfigError(f"{spec!r} is not a range A:B or a list I,J,...", key=opt)
        lo, hi = (_int_or_none(x, opt, spec) for x in parts)
        n = avail[-1] + 1
        lo = 0 if lo is None else (lo + n if lo < 0 else lo)
        hi = n if hi is None else (hi + n if hi < 0 else hi)
        chosen = [i for i in avail if lo <= i < hi]
        if not chosen:
            raise ConfigError(f"no episode in {spec!r}; {have}", key=opt)
        return chosen
    chosen: list[int] = []
    for item in spec.split(","):
        i = _int_or_none(item, opt, spec)
        if i is None:
            raise ConfigError(f"{spec!r} is not a range A:B or a list I,J,...", key=opt)
        if i < 0:
            i += avail[-1] + 1
        if i not in avail:
            raise ConfigError(f"no episode {item.strip()}; {have}", key=opt)
        if i not in chosen:
            chosen.append(i)
    return chosen


def episode_rows(ticks: np.ndarray, episodes: Sequence[dict]) -> list[tuple[int, slice]]:
    """Split recorded rows by episode.

    Parameters
    ----------
    ticks : numpy.ndarray
        ``/ticks``: the (sorted) tick of every recorded row.
    episodes : sequence of dict
        ``Trace.episodes``: ``index``, ``start_tick`` and ``end_tick`` (both inclusive).

    Returns
    -------
    list of (int, slice)
        ``(episode index, row slice)`` for every episode, in order. Rows recorded after the
        last complete episode (a run still going, or killed) form one more entry whose index
        follows the last one. Episodes with no recorded row get an empty slice.
    """
    ticks = np.asarray(ticks)
    out = []
    last_row, next_index = 0, 0
    for e in episodes:
        lo = int(np.searchsorted(ticks, e["start_tick"], "left"))
        hi = int(np.searchsorted(ticks, e["end_tick"], "right"))
        out.append((int(e["index"]), slice(lo, max(lo, hi))))
        last_row, next_index = max(last_row, hi), int(e["index"]) + 1
    if last_row < len(ticks):
        out.append((next_index, slice(last_row, len(ticks))))
    return out


# ------------------------------------------------------------------------------ helpers


def _groups(trace: Trace, args: argparse.Namespace) -> list[str]:
    names = list(args.groups) if args.groups else sorted(trace.groups)
    if not names:
        raise ConfigError("the trace records no groups", key="--groups")
    for name in names:  # fail on a missing group/state before drawing anything
        groups = trace.groups
        if name not in groups or args.state not in groups[name]:
            trace.group(name, args.state, slice(0, 0))  # raises the Trace's ConfigError
    return names


def _rows(trace: Trace, args: argparse.Namespace) -> tuple[slice | None, np.ndarray]:
    """Return the ``--ticks`` slice and the ticks of the rows it selects (at least one)."""
    ticks = trace.ticks
    if len(ticks) == 0:
        raise ConfigError("the trace has no recorded rows", key=None)
    sel = parse_ticks(args.ticks)
    chosen = ticks if sel is None else ticks[_row_slice(ticks, sel)]
    if len(chosen) == 0:
        raise ConfigError(f"no recorded tick in {args.ticks!r} (recorded: ticks "
                          f"{ticks[0]}..{ticks[-1]})", key="--ticks")
    return sel, chosen


def _row_slice(ticks: np.ndarray, sel: slice) -> slice:
    """Rows with ``sel.start <= tick < sel.stop``, every ``sel.step``-th (as ``Trace.group``)."""
    lo = 0 if sel.start is None else int(np.searchsorted(ticks, sel.start, "left"))
    hi = len(ticks) if sel.stop is None else int(np.searchsorted(ticks, sel.stop, "left"))
    return slice(lo, max(lo, hi), sel.step)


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


@PLOTS.register("time")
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


@PLOTS.register("space")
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


# ------------------------------------------------------------------------------ entry points


def load_trace_plugins(trace: Trace) -> dict[str, str]:
    """Load the plugins listed under ``plugins:`` of the trace's stored system YAML.

    Parameters
    ----------
    trace : Trace
        The trace.

    Returns
    -------
    dict of str to str
        Plugins that could not be loaded (not installed, or failing on import), with the
        reason; the generic kinds work without them.
    """
    import yaml

    from .plugins import load_plugin

    text = trace.system_yaml
    if not text:
        return {}
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        return {}
    plugins = data.get("plugins") if isinstance(data, dict) else None
    failed: dict[str, str] = {}
    for name in plugins if isinstance(plugins, list) else []:
        try:
            load_plugin(str(name))
        except ConfigError as e:
            failed[str(name)] = e.message
        except Exception as e:  # a plugin failing on import must not stop the generic kinds
            failed[str(name)] = f"{type(e).__name__}: {e}"
    for name, why in failed.items():
        log.debug("plot: plugin %r not loaded: %s", name, why)
    return failed


def figure(trace: Trace | str | Path, kind: str, **options: Any) -> Figure:
    """Make one plot of a trace (the Python face of ``neurosim plot``).

    Parameters
    ----------
    trace : Trace or path
        The trace (a path is opened and closed here).
    kind : str
        A registered plot kind.
    **options
        Plot options by name (see :func:`default_args`), e.g. ``groups=["ring"]``.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not shown; save it with ``fig.savefig``).

    Raises
    ------
    neurosim.errors.ConfigError
        For an unknown kind, group, state or option value, or when matplotlib is missing.
    """
    args = default_args(**options)
    if isinstance(trace, Trace):
        return _make(trace, kind, args)
    with Trace(trace) as tr:
        return _make(tr, kind, args)


def _make(trace: Trace, kind: str, args: argparse.Namespace) -> Figure:
    _matplotlib()
    failed = load_trace_plugins(trace)
    if kind not in PLOTS:
        try:
            PLOTS.get(kind, key="--kind")
        except ConfigError as e:
            if failed:
                e.message += "; not loaded: " + ", ".join(
                    f"plugin {n!r} ({why})" for n, why in failed.items())
            raise
    return PLOTS.get(kind)(trace, args)


def cmd_plot(args: argparse.Namespace) -> int:
    """Run ``neurosim plot``: make the figure, save it, print its path.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``plot`` subcommand.

    Returns
    -------
    int
        0 on success (errors are raised as :class:`~neurosim.errors.ConfigError`).
    """
    mpl = _matplotlib()
    if "matplotlib.pyplot" not in sys.modules:
        mpl.use("Agg")  # headless; figures here never need pyplot anyway
    trace_path = Path(args.trace)
    out = Path(args.output) if args.output else trace_path.with_name(
        f"{trace_path.stem}_{args.kind}.png")
    from matplotlib.figure import Figure

    supported = Figure().canvas.get_supported_filetypes()
    fmt = out.suffix.lstrip(".").lower()
    if fmt not in supported:
        raise ConfigError(f"cannot write {out.name!r}: the suffix must be one of "
                          f"{', '.join(sorted(supported))}", key="--output")
    with Trace(trace_path) as trace:
        fig = _make(trace, args.kind, args)
    if out.exists() and out.is_dir():
        raise ConfigError(f"output is a directory: {out}", key="--output")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=args.dpi)
    print(out)
    return 0
