"""Experiment (c) metrics: one trace reduced to TRT, ROI time, straightness and the searches.

The definitions (leaving the nest, TRT, baseline, ROI, monotone anchors, straightness) are
those of :mod:`synthant.paper.manipulation`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..stats import finite_or_none

ARENA = "arena"
ROI_RADIUS = 0.35  # m, docs/model.md §4.3
BASELINE_RUNS = 5  # runs 17..21 before the manipulation at 22


def leave_index(xy: np.ndarray, nest: Sequence[float] | np.ndarray, nest_radius: float) -> int:
    """Index of the first pose outside the nest disc (see the module notes).

    Parameters
    ----------
    xy : numpy.ndarray
        ``(n, 2)`` positions of one run.
    nest : (float, float)
        Nest centre.
    nest_radius : float
        Nest radius (m).

    Returns
    -------
    int
        The first index with distance > ``nest_radius``; ``n - 1`` if the robot never left.
    """
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    d = np.hypot(xy[:, 0] - nest[0], xy[:, 1] - nest[1])
    out = np.flatnonzero(d > nest_radius)
    return int(out[0]) if out.size else max(len(xy) - 1, 0)


def path_length(xy: np.ndarray) -> float:
    """Length of a polyline ``(n, 2)`` (m); 0 for fewer than two points."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    if len(xy) < 2:
        return 0.0
    return float(np.hypot(*np.diff(xy, axis=0).T).sum())


def straightness(xy: np.ndarray, distance: float) -> float:
    """``distance / path length`` (c7); NaN for a path of length 0."""
    length = path_length(xy)
    return distance / length if length > 0 else math.nan


def roi_time(xy: np.ndarray, centres: np.ndarray, radius: float, dt: float) -> float:
    """Seconds spent within ``radius`` of any of ``centres`` (``(K, 2)``), ``dt`` per pose."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    c = np.asarray(centres, dtype=float).reshape(-1, 2)
    if len(xy) == 0 or len(c) == 0:
        return 0.0
    d = np.hypot(xy[:, None, 0] - c[None, :, 0], xy[:, None, 1] - c[None, :, 1])
    return float((d <= radius).any(axis=1).sum() * dt)


def baseline_stats(trt: Sequence[float], remove_run: int, n: int = BASELINE_RUNS
                   ) -> tuple[float, float]:
    """Mean and sample SD of the TRTs of the ``n`` runs before ``remove_run`` (1-based).

    Run 1 (exploration from an empty memory) is never part of the baseline.
    """
    first = max(2, remove_run - n)
    vals = np.asarray(trt[first - 1:remove_run - 1], dtype=float)
    vals = vals[np.isfinite(vals)]
    if vals.size == 0:
        return math.nan, math.nan
    sd = float(np.std(vals, ddof=1)) if vals.size > 1 else 0.0
    return float(vals.mean()), sd


def normalised(trt: Sequence[float], baseline: float) -> list[float]:
    """TRT_k / baseline for every run (Fig. 9)."""
    return [float(t) / baseline if baseline and math.isfinite(baseline) else math.nan
            for t in trt]


def anchors_monotone(anchors: Sequence[dict], tol: float = 1e-9) -> bool:
    """Whether one search's anchors approach the PI origin (the nest) monotonically.

    Parameters
    ----------
    anchors : list of dict
        ``search_anchor`` payloads (``x``, ``y``, ``cause``) of one search, in order.
    tol : float
        Allowed increase of the distance (m), for rounding.

    Returns
    -------
    bool
        True if there are at least two anchors before the first ``reset`` and their distances
        to the origin never increase.
    """
    seq = []
    for a in anchors:
        if a.get("cause") == "reset":
            break
        seq.append(math.hypot(float(a["x"]), float(a["y"])))
    if len(seq) < 2:
        return False
    return all(b <= a + tol for a, b in zip(seq, seq[1:], strict=False))


def split_searches(events: Sequence[dict]) -> list[dict]:
    """Group one run's ``search`` / ``search_anchor`` events into searches.

    Returns
    -------
    list of dict
        One per search start: ``cause``, ``tick`` (start), ``end`` (reason or None),
        ``anchors`` (payloads, in order).
    """
    out: list[dict] = []
    for ev in events:
        p = ev["payload"]
        if ev["kind"] == "search" and p.get("phase") == "start":
            out.append({"cause": p.get("cause"), "tick": int(ev["tick"]), "end": None,
                        "anchors": []})
        elif ev["kind"] == "search" and p.get("phase") == "end" and out:
            out[-1]["end"] = p.get("ended")
        elif ev["kind"] == "search_anchor" and out:
            out[-1]["anchors"].append(p)
    return out


def trace_metrics(path: str | Path, remove_run: int, restore_run: int) -> dict[str, Any]:
    """Reduce one trace of the experiment to its per-seed metrics (JSON data).

    Parameters
    ----------
    path : str or Path
        A trace of ``manipulation.yaml`` (pose per tick, events, episodes).
    remove_run, restore_run : int
        1-based runs of the removal and of the restoration.

    Returns
    -------
    dict
        ``trt`` (s per run), ``outcomes``, ``baseline``, ``baseline_sd``, ``norm_trt``,
        ``t_roi`` and ``d_roi`` (per run), ``straightness`` (per run), the manipulation run's
        ``searches`` (cause, start/end, anchors in the PI frame), ``anchors_monotone``,
        ``closest_nest`` (m, after the first search started), ``nest_feeder`` (D), and the
        protocol (``remove_run``, ``restore_run``, ``runs``). NaN is stored as None.
    """
    from neurosim.trace import Trace

    from ...plots import ArenaGeometry, episode_paths

    with Trace(path) as tr:
        geom = ArenaGeometry.from_attrs(tr.dataset_attrs(f"modules/{ARENA}"))
        dt = tr.dt * float(tr.attrs.get("record_every", 1))
        episodes = tr.episodes
        ticks = tr.ticks
        paths = episode_paths(ticks, tr.module(ARENA, "pose"), episodes)
        events = tr.events()
        seed = int(tr.attrs.get("seed", -1))
    ids = geom.landmark_ids
    middle = np.array([geom.landmark_positions[ids.index(n)] for n in ("M1", "M2")
                       if n in ids]).reshape(-1, 2)
    dist = float(np.hypot(*(geom.feeder - geom.nest)))
    trt, outcomes, t_roi, d_roi, straight = [], [], [], [], []
    for e in episodes:
        xy = paths.get(e["index"], np.zeros((0, 3)))[:, :2]
        outcomes.append(e["outcome"])
        if len(xy) == 0:
            trt.append(math.nan)
            t_roi.append(math.nan)
            d_roi.append(math.nan)
            straight.append(math.nan)
            continue
        k = leave_index(xy, geom.nest, geom.nest_radius)
        t = (len(xy) - 1 - k) * dt
        trt.append(t)
        roi = roi_time(xy[k:], middle, ROI_RADIUS, dt)
        t_roi.append(roi)
        d_roi.append(roi / t if t > 0 else math.nan)
        straight.append(straightness(xy, dist))
    base, sd = baseline_stats(trt, remove_run)
    # the manipulation run: its searches and how close it came back to the nest
    m_ep = remove_run - 1
    run_events = [ev for ev in events if ev["episode"] == m_ep
                  and ev["kind"] in ("search", "search_anchor")]
    searches = split_searches(run_events)
    closest = math.nan
    if searches and m_ep in paths:
        start = next(e["start_tick"] for e in episodes if e["index"] == m_ep)
        xy = paths[m_ep][:, :2]
        after = xy[max(0, searches[0]["tick"] - start):]
        if len(after):
            closest = float(np.hypot(after[:, 0] - geom.nest[0], after[:, 1] - geom.nest[1]).min())
    monotone = any(anchors_monotone(s["anchors"]) for s in searches)
    missing = sum(1 for ev in events if ev["episode"] == m_ep and ev["kind"] == "missing")
    return {
        "seed": seed,
        "trace": str(path),
        "runs": len(episodes),
        "remove_run": remove_run,
        "restore_run": restore_run,
        "dt": dt,
        "nest_feeder": dist,
        "trt": [finite_or_none(v) for v in trt],
        "outcomes": outcomes,
        "baseline": finite_or_none(base),
        "baseline_sd": finite_or_none(sd),
        "norm_trt": [finite_or_none(v) for v in normalised(trt, base)],
        "t_roi": [finite_or_none(v) for v in t_roi],
        "d_roi": [finite_or_none(v) for v in d_roi],
        "straightness": [finite_or_none(v) for v in straight],
        "missing_events": missing,
        "searches": [{"cause": s["cause"], "end": s["end"], "start_tick": s["tick"],
                      "anchors": [[float(a["x"]), float(a["y"]), a.get("cause")]
                                  for a in s["anchors"]]} for s in searches],
        "anchors_monotone": bool(monotone),
        "closest_nest": finite_or_none(closest),
    }
