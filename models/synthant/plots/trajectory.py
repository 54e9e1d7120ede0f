"""The ``trajectory`` plot kind: the arena and the robot's path in each chosen episode."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from neurosim.plugin import Trace, new_figure, plot_kind, plot_option

from .arena import draw_arena, figure_size, removed_handle
from .episodes import EPISODE_OPTIONS, describe, load, set_title

__all__ = ["trajectory"]

MAX_LEGEND = 10  # episodes; more get a colour bar


@plot_kind("trajectory", *EPISODE_OPTIONS,
           plot_option("--color", "colour paths by episode or by time in the episode "
                                  "[episode]", choices=["episode", "time"], default="episode"))
def trajectory(trace: Trace, args: argparse.Namespace) -> Any:
    """Arena, landmarks and the robot's path in each chosen episode.

    Parameters
    ----------
    trace : Trace
        A trace with a ``synthant.arena`` module.
    args : argparse.Namespace
        ``episodes``, ``module``, ``color`` (``"episode"`` or ``"time"``), ``title``.

    Returns
    -------
    matplotlib.figure.Figure
        Landmarks are drawn where they were in the last chosen episode (removed ones hollow
        at their layout place).
    """
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.collections import LineCollection
    from matplotlib.colors import BoundaryNorm, Normalize
    from matplotlib.lines import Line2D
    from matplotlib.ticker import MaxNLocator

    geom, paths, landmarks = load(trace, args)
    chosen = list(paths)
    by_time = args.color == "time"
    legend = not by_time and len(chosen) <= MAX_LEGEND
    fig = new_figure(figure_size(geom, right=2.6 if legend else 1.3, below=0.0 if legend else 0.4))
    ax = fig.add_subplot()
    draw_arena(ax, geom, landmarks)
    outcomes = {e["index"]: e["outcome"] for e in trace.episodes}
    dt = trace.dt * float(trace.attrs.get("record_every", 1))
    if by_time:
        cmap = colormaps["viridis"]
        longest = max(len(p) for p in paths.values())
        norm = Normalize(0.0, max(dt * (longest - 1), dt))
    elif legend:
        cmap, norm = colormaps["tab10"], None
    else:
        cmap = colormaps["viridis"]
        edges = np.arange(chosen[0] - 0.5, chosen[-1] + 1.0)
        norm = (BoundaryNorm(edges, cmap.N) if len(edges) <= 64
                else Normalize(chosen[0], chosen[-1]))
    handles = []
    color: Any  # a matplotlib colour: a name or an RGBA tuple
    for k, (i, p) in enumerate(paths.items()):
        xy = p[:, :2]
        if by_time:
            segs = np.stack([xy[:-1], xy[1:]], axis=1)
            lc = LineCollection(list(segs), cmap=cmap, norm=norm, lw=1.2, zorder=2)
            lc.set_array(dt * np.arange(len(segs)))
            ax.add_collection(lc)
            color = "0.2"
        else:
            color = cmap(k % 10) if norm is None else cmap(norm(i))  # no norm: the legend
            ax.plot(xy[:, 0], xy[:, 1], color=color, lw=1.2, alpha=0.9, zorder=2)
        ax.plot(*xy[0], "o", ms=5, mfc="white", mec=color, mew=1.2, zorder=7)
        ax.plot(*xy[-1], "x", ms=6, color=color, mew=1.5, zorder=7)
        if legend:
            outcome = outcomes.get(i, "running")
            handles.append(Line2D([], [], color=color, lw=1.5,
                                  label=f"ep {i}: {outcome}, {dt * (len(p) - 1):.1f} s"))
    marks = [Line2D([], [], ls="", marker="o", mfc="white", mec="0.2", label="start"),
             Line2D([], [], ls="", marker="x", color="0.2", label="end"),
             *removed_handle(landmarks)]
    if legend:
        ax.legend(handles=handles + marks, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  fontsize="small", frameon=False)
    else:
        fig.legend(handles=marks, loc="outside lower center", ncol=len(marks),
                   fontsize="small", frameon=False)
        if by_time:
            fig.colorbar(lc, ax=ax, label="time in episode (s)", shrink=0.8, pad=0.02)
        else:
            cb = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, label="episode",
                              shrink=0.8, pad=0.02)
            cb.ax.yaxis.set_major_locator(MaxNLocator(nbins=8, integer=True))
            cb.ax.minorticks_off()
    set_title(fig, trace, args, f"trajectories, {describe(chosen)}")
    return fig
