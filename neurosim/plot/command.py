"""``neurosim plot TRACE.h5 --kind KIND``: the command, its options and the Python face.

The options come from the plot kinds (see :mod:`neurosim.plot.kinds`): the engine's own kinds
declare theirs, and each installed plugin's kinds declare the rest. The ``plot`` parser
therefore loads the installed plugins when it is first used (``neurosim plot --help`` included),
not when the ``neurosim`` parser is built, so other commands never import a plugin their system
does not list.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import ConfigError
from ..trace import Trace
from .kinds import PLOTS, PlotOption, kind_options, kinds_using, matplotlib_module, plot_options

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["add_parser", "cmd_plot", "default_args", "figure", "load_trace_plugins"]

log = logging.getLogger("neurosim")

EPILOG = """examples:
  neurosim plot traces/wta_ring.h5 --kind time --groups ring pool
  neurosim plot traces/wta_ring.h5 --kind time --groups ring --cells      # cell x time image
  neurosim plot traces/wta_ring.h5 --kind time --groups ring --cells 6 7 8 --ticks 0:100
  neurosim plot traces/wta_ring.h5 --kind space --groups ring --tick 150
  neurosim plot traces/wta_ring.h5 --kind space --groups ring --ticks 100:300 -o ring.svg

The output format follows the suffix of -o (png, svg, pdf ...). The plugins a trace's system
lists are loaded before its kind is looked up; the options are those of the kinds of the
engine and of every installed plugin (listed above).
"""


def _common_options(p: argparse.ArgumentParser) -> None:
    """Add the options every kind has (output and title)."""
    p.add_argument("-o", "--output", metavar="FIG.png",
                   help="output file (default: <trace stem>_<kind>.png next to the trace)")
    p.add_argument("--dpi", type=int, default=120, help="resolution of raster output [120]")
    p.add_argument("--title", help="figure title (default: system name and what is shown)")


def _kind_options(p: argparse.ArgumentParser) -> None:
    """Add the options of every registered kind, one argument group per set of kinds."""
    groups: dict[tuple[str, ...], list[PlotOption]] = {}
    for dest, opt in plot_options().items():
        groups.setdefault(tuple(kinds_using(dest)), []).append(opt)
    for kinds, opts in groups.items():
        g = p.add_argument_group(f"{', '.join(kinds)} plots")
        for opt in opts:
            g.add_argument(opt.flag, dest=opt.dest, help=opt.help, **opt.settings)


def _load_plugins(names: Iterable[str]) -> dict[str, str]:
    """Load plugins by name; return those that failed, with the reason (they are optional)."""
    from ..plugins import load_plugin

    failed: dict[str, str] = {}
    for name in names:
        try:
            load_plugin(name)
        except ConfigError as e:
            failed[name] = e.message
        except Exception as e:  # a plugin failing on import must not stop the generic kinds
            failed[name] = f"{type(e).__name__}: {e}"
    for name, why in failed.items():
        log.debug("plot: plugin %r not loaded: %s", name, why)
    return failed


class _PlotParser(argparse.ArgumentParser):
    """The ``plot`` parser: adds the kinds' options (after loading the plugins) on first use."""

    _complete = False

    def parse_known_args(self, args: Sequence[str] | None = None,  # type: ignore[override]
                         namespace: argparse.Namespace | None = None
                         ) -> tuple[argparse.Namespace, list[str]]:
        if not self._complete:
            from ..plugins import available

            _load_plugins(sorted(available()))
            _kind_options(self)
            for action in self._actions:
                if action.dest == "kind":
                    action.help = f"plot kind: {', '.join(PLOTS.names())}"
            self._complete = True
        return super().parse_known_args(args, namespace)


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``plot`` subcommand to ``neurosim``'s subparsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``ArgumentParser.add_subparsers`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The ``plot`` parser; the kinds' options are added when it first parses.
    """
    # argparse has no per-subcommand parser class argument; the action's class attribute is
    # swapped for this one call
    parser_class = subparsers._parser_class
    subparsers._parser_class = _PlotParser
    try:
        p = subparsers.add_parser(
            "plot", help="plot a trace to PNG/SVG (time, space and the plugins' kinds)",
            description="Plot a trace. Kinds: time and space (any trace), plus those of the "
                        "plugins the trace's system used.",
            epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    finally:
        subparsers._parser_class = parser_class
    p.add_argument("trace", help="HDF5 trace file")
    p.add_argument("--kind", required=True, metavar="KIND", help="plot kind")
    _common_options(p)
    return p


def default_args(**options: Any) -> argparse.Namespace:
    """Return the options namespace with every default, updated with ``options``.

    Parameters
    ----------
    **options
        Option values by destination name, e.g. ``groups=["ring"], ticks="0:100"``; the
        options are those of the registered kinds.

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
    _common_options(p)
    _kind_options(p)
    ns = p.parse_args([])
    unknown = set(options) - set(vars(ns))
    if unknown:
        raise TypeError(f"unknown plot option(s) {sorted(unknown)}; known: {sorted(vars(ns))}")
    for key, value in options.items():
        setattr(ns, key, value)
    return ns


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

    text = trace.system_yaml
    if not text:
        return {}
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        return {}
    plugins = data.get("plugins") if isinstance(data, dict) else None
    return _load_plugins(str(n) for n in (plugins if isinstance(plugins, list) else []))


def figure(trace: Trace | str | Path, kind: str, **options: Any) -> Figure:
    """Make one plot of a trace (the Python face of ``neurosim plot``).

    Parameters
    ----------
    trace : Trace or path
        The trace (a path is opened and closed here).
    kind : str
        A registered plot kind (or one of the trace's plugins).
    **options
        Plot options by name (see :func:`default_args`), e.g. ``groups=["ring"]``.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not shown; save it with ``fig.savefig``).

    Raises
    ------
    neurosim.errors.ConfigError
        For an unknown kind, group, state or option value, an option the kind does not take,
        or when matplotlib is missing.
    TypeError
        For an option name no registered kind declares.
    """
    if isinstance(trace, Trace):
        return _make(trace, kind, options)
    with Trace(trace) as tr:
        return _make(tr, kind, options)


def _make(trace: Trace, kind: str, options: dict[str, Any] | argparse.Namespace) -> Figure:
    """Load the trace's plugins, check the kind and its options, and make the figure."""
    matplotlib_module()
    failed = load_trace_plugins(trace)
    if kind not in PLOTS:
        try:
            PLOTS.get(kind, key="--kind")
        except ConfigError as e:
            if failed:
                e.message += "; not loaded: " + ", ".join(
                    f"plugin {n!r} ({why})" for n, why in failed.items())
            raise
    args = default_args(**options) if isinstance(options, dict) else options
    own = {o.dest for o in kind_options(kind)}
    for dest, opt in plot_options().items():
        if dest not in own and getattr(args, dest, opt.default) != opt.default:
            takes = ", ".join(o.flag for o in kind_options(kind)) or "none beyond -o/--title"
            raise ConfigError(f"plot kind {kind!r} takes no {opt.flag} (its options: {takes})",
                              key=opt.flag)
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
    mpl = matplotlib_module()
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
