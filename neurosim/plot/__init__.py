"""Plots of a trace: ``neurosim plot TRACE.h5 --kind KIND`` (docs/design.md §6, style §3.5).

A plot kind is a function ``f(trace, args) -> matplotlib.figure.Figure`` registered with
:func:`plot_kind`, which also declares the command-line options the kind reads; ``args`` is the
parsed command line (an :class:`argparse.Namespace`, see :func:`default_args`). The engine's
kinds are generic, ``time`` and ``space`` (:mod:`neurosim.plot.generic`); plugins add their own
with their options, and the plugins a trace's system used are loaded before the kind is looked
up.

The package: :mod:`~neurosim.plot.kinds` (the registry, options, figures),
:mod:`~neurosim.plot.selection` (tick ranges and episodes), :mod:`~neurosim.plot.generic` (the
engine's kinds) and :mod:`~neurosim.plot.command` (the command and :func:`figure`).

Figures are made with :class:`matplotlib.figure.Figure`, not pyplot, so nothing here needs a
display or a GUI backend, and a figure is freed when it is no longer referenced. matplotlib is
imported only when a plot is made (it is the optional ``plot`` extra).
"""

from __future__ import annotations

from . import generic  # noqa: F401  (registers "time" and "space")
from .command import add_parser, cmd_plot, default_args, figure, load_trace_plugins
from .kinds import PLOTS, PlotOption, kind_options, new_figure, plot_kind, plot_option
from .selection import episode_rows, parse_ticks, select_episodes

__all__ = [
    "PLOTS",
    "PlotOption",
    "add_parser",
    "cmd_plot",
    "default_args",
    "episode_rows",
    "figure",
    "kind_options",
    "load_trace_plugins",
    "new_figure",
    "parse_ticks",
    "plot_kind",
    "plot_option",
    "select_episodes",
]
