"""Experiment (b) metrics: con(t) and T_ε of the middle pair's first search in a branch trace."""

from __future__ import annotations

from collections.abc import Collection, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

MIDDLE = ("M1", "M2")
EPS = 0.6


def middle_channels(landmark_ids: Sequence[str], landmark_hue_deg: ArrayLike,
                    channel_hue_deg: ArrayLike, names: Collection[str] = MIDDLE) -> list[int]:
    """Hue channels whose nearest landmark hue is one of ``names`` (ties belong to none).

    The identity of a landmark is the winning hue channel, which may be either neighbour of
    its hue (22.5° + 45° k against channels every 15°).
    """
    lh = np.asarray(landmark_hue_deg, dtype=float)
    out = []
    for c, h in enumerate(np.asarray(channel_hue_deg, dtype=float)):
        d = np.abs((lh - h + 180.0) % 360.0 - 180.0)
        best = np.flatnonzero(np.isclose(d, d.min()))
        if best.size == 1 and str(landmark_ids[best[0]]) in names:
            out.append(c)
    return out


def extract_search(ticks: ArrayLike, con: ArrayLike, events: list[dict[str, Any]], episode: int,
                   channels: Collection[int], dt: float, window: float = 120.0,
                   eps: float = EPS) -> dict[str, Any]:
    """con(t) and T_ε of the first search of ``episode`` for a landmark in ``channels``.

    Parameters
    ----------
    ticks : array_like of int
        Recorded ticks (every tick).
    con : array_like of float
        The ``confidence`` group's act per recorded tick (the module output of the tick before).
    events : list of dict
        ``search`` events (``tick``, ``episode``, ``payload``) of the trace.
    episode : int
        Episode index of the run (run − 1).
    channels : collection of int
        Identity channels of the landmarks whose search counts.
    dt, window, eps : float
        Tick length (s), con(t) length (s), threshold ε.

    Returns
    -------
    dict
        ``searched`` (bool); when True also ``kind``, ``theta_used``, ``landmark``, ``ended``,
        ``con_end``, ``duration`` (s), ``t_eps`` (s; ``None`` for never, i.e. ∞) and ``curve``
        (con at 0, 1, …, ``window`` s); ``n_searches`` (searches started in the run).
    """
    ticks = np.asarray(ticks, dtype=np.int64)
    con = np.asarray(con, dtype=float).ravel()
    ev = sorted((e for e in events if e["episode"] == episode), key=lambda e: e["tick"])
    starts = [e for e in ev if e["payload"].get("phase") == "start"]
    chans = {int(c) for c in channels}
    mine = [e for e in starts if e["payload"].get("landmark") in chans]
    rec: dict[str, Any] = {"searched": bool(mine), "n_searches": len(starts)}
    if not mine:
        return rec
    s = mine[0]
    t0, pl = int(s["tick"]), s["payload"]
    end = next((e for e in ev if e["tick"] >= t0 and e["payload"].get("phase") == "end"), None)
    if end is None:  # the trace stops during the search: it never ended
        te, ended, con_end = None, None, None
    else:
        te, ended, con_end = int(end["tick"]), end["payload"]["ended"], end["payload"]["con"]
    n = int(round(window / dt))
    k = np.arange(n + 1)
    rows = np.searchsorted(ticks, t0 + 1 + k)  # con of tick t0 + k is in the row of t0 + k + 1
    have = (rows < ticks.size) & (ticks[np.minimum(rows, ticks.size - 1)] == t0 + 1 + k)
    cur = np.where(have, con[np.minimum(rows, ticks.size - 1)], np.nan)
    if te is not None:
        cur[k >= te - t0] = con_end
    else:  # hold the last recorded value
        last = np.flatnonzero(have)
        cur[~have] = cur[last[-1]] if last.size else pl["con"]
    cur[0] = pl["con"] if not have[0] else cur[0]
    secs = np.round(np.arange(int(window) + 1) / dt).astype(int)
    confident = ended == "confident" and con_end is not None and con_end > eps
    rec.update({
        "kind": pl.get("cause"), "theta_used": pl.get("theta"), "landmark": pl.get("landmark"),
        "ended": ended, "con_end": con_end,
        "duration": None if te is None else (te - t0) * dt,
        "t_eps": (te - t0) * dt if confident and te is not None else None,
        "curve": [float(x) for x in cur[secs]],
    })
    return rec


def search_from_trace(path: str | Path, episode: int, window: float = 120.0) -> dict[str, Any]:
    """:func:`extract_search` on a branch trace, for the middle pair's hue channels."""
    from neurosim.trace import Trace

    with Trace(path) as tr:
        arena = tr.dataset_attrs("modules/arena")
        ctx = tr.dataset_attrs("modules/contextual")
        chans = middle_channels(arena["landmark_ids"], arena["landmark_hue_deg"],
                                ctx["channel_hue_deg"])
        return extract_search(tr.ticks, tr.group("confidence", "act"), tr.events("search"),
                              episode, chans, tr.dt, window)
