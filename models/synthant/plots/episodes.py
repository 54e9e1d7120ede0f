"""The episodes a plot shows: the shared options, each episode's path, and the title."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from neurosim.plugin import ConfigError, Trace, episode_rows, plot_option, select_episodes

from .arena import ArenaGeometry, arena_module

__all__ = ["EPISODE_OPTIONS", "describe", "episode_paths", "load", "set_title"]

#: the options both kinds read
EPISODE_OPTIONS = (
    plot_option("--episodes", "episode indices: a range A:B (B excluded; ends optional, "
                              "negative counts from the last) or a list 0,3,7 (default: all)",
                metavar="A:B|I,J,..."),
    plot_option("--module", "the arena module (process name) whose data to plot (default: the "
                            "first with a nest)", metavar="PROCESS"),
)


def episode_paths(ticks: np.ndarray, pose: np.ndarray, episodes: list[dict]
                  ) -> dict[int, np.ndarray]:
    """Split the recorded poses by episode.

    Parameters
    ----------
    ticks : numpy.ndarray
        ``(T,)`` recorded ticks.
    pose : numpy.ndarray
        ``(T, 3)`` recorded ``x, y, heading``.
    episodes : list of dict
        ``Trace.episodes`` (``index``, ``start_tick``, ``end_tick`` inclusive).

    Returns
    -------
    dict of int to numpy.ndarray
        Episode index → its ``(n, 3)`` poses (an episode still running at the end of the
        trace is included under the next index). Episodes with no recorded row are left out.
    """
    n = min(len(ticks), len(pose))
    return {i: pose[rows] for i, rows in episode_rows(ticks[:n], episodes)
            if rows.stop > rows.start}


def _episode_landmarks(trace: Trace, module: str, episodes: list[dict], shown: int
                       ) -> np.ndarray | None:
    """Return the landmark positions of episode ``shown`` (``None`` if not recorded)."""
    if "landmarks" not in trace.modules.get(module, {}):
        return None
    rows = [k for k, e in enumerate(episodes) if e["index"] == shown]
    if not rows:
        return None
    table = trace.module(module, "landmarks")
    return table[rows[0]] if rows[0] < len(table) else None


def load(trace: Trace, args: argparse.Namespace
         ) -> tuple[ArenaGeometry, dict[int, np.ndarray], np.ndarray | None]:
    """Return the geometry, the chosen episodes' paths and the landmarks to draw.

    Parameters
    ----------
    trace : Trace
        A trace with an arena module.
    args : argparse.Namespace
        ``episodes`` and ``module`` (:data:`EPISODE_OPTIONS`).

    Returns
    -------
    geometry : ArenaGeometry
        The arena.
    paths : dict of int to numpy.ndarray
        The chosen episodes' ``(n, 3)`` poses, by episode index.
    landmarks : numpy.ndarray or None
        The landmark positions of the last chosen episode, if recorded.

    Raises
    ------
    neurosim.errors.ConfigError
        If the trace has no arena module, no poses, or no episode matches ``--episodes``.
    """
    module = arena_module(trace, args.module)
    geom = ArenaGeometry.from_attrs(trace.dataset_attrs(f"modules/{module}"))
    if "pose" not in trace.modules[module]:
        raise ConfigError(f"module {module!r} recorded no 'pose'", key="--module")
    episodes = trace.episodes
    paths = episode_paths(trace.ticks, trace.module(module, "pose"), episodes)
    if not paths:
        raise ConfigError("the trace has no recorded poses")
    chosen = select_episodes(args.episodes, list(paths))
    landmarks = _episode_landmarks(trace, module, episodes, chosen[-1])
    return geom, {i: paths[i] for i in chosen}, landmarks


def describe(chosen: list[int]) -> str:
    """Name the chosen episodes for a title: ``episode 3``, ``episodes 0–9``, a list."""
    if len(chosen) == 1:
        return f"episode {chosen[0]}"
    if chosen == list(range(chosen[0], chosen[-1] + 1)):
        return f"episodes {chosen[0]}\u2013{chosen[-1]}"
    text = ", ".join(str(i) for i in chosen[:8])
    return f"episodes {text}{', ...' if len(chosen) > 8 else ''}"


def set_title(fig: Any, trace: Trace, args: argparse.Namespace, what: str) -> None:
    """Title ``fig`` with ``--title`` or ``<system name>: <what>``."""
    name = trace.attrs.get("system_name", trace.path.stem)
    fig.suptitle(args.title or f"{name}: {what}")
