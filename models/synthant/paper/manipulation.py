"""Experiment (c): the manipulation / restoration task (spec §4.3, Figs. 8-9, §10.2-10.3).

``run_seed`` runs ``systems/experiments/manipulation.yaml`` for one seed (25 runs nest ->
feeder in arena C; run 22 without the middle pair M1, M2, runs 23-25 with it restored) and
reduces the trace to per-seed metrics; ``criteria`` evaluates c1-c7 with the §4 rule
(:func:`synthant.paper.stats.criterion`); ``figures`` draws Fig. 9 (normalised TRT per run)
and Fig. 8 (density maps of runs 21, 22, 23, 25).

Definitions (decided here, the spec leaves them open)
-----------------------------------------------------
* **Leaving the nest** is the first recorded tick of a run at which the robot's centre is
  outside the nest disc (distance to the nest centre > ``nest_radius``, 0.10 m). A run starts
  at the nest centre, so this is the moment the robot has crossed the nest's rim; a robot
  that never leaves counts from its last tick (TRT 0 would hide a stuck run, so it cannot
  happen for a run that reached the feeder, which lies outside the nest).
* **TRT_k** = (end tick - leaving tick) x dt. A run that timed out (or stopped) has no feeder
  contact: its TRT is the time until it ended, a lower bound, and ``outcomes`` says so. A
  censored value can only make c1 harder to fail and the baseline larger; both are visible in
  the per-seed ``outcomes``.
* **Baseline** = mean(TRT_17..21), i.e. the five runs before the manipulation (runs
  ``remove_run - 5 .. remove_run - 1``, never run 1, the exploration run); SD is the sample
  standard deviation (ddof = 1) of the same runs.
* **ROI** = within 0.35 m (centre distance) of either middle-pair position of the layout
  (the union of two discs). ``T_ROI(k)`` is the time (s) the robot spends in it in run k
  after leaving the nest; ``D_ROI(k) = T_ROI(k) / TRT_k`` (the original c6's fraction).
* **Search anchors** are the ``search_anchor`` events of the manipulation run, in the PI
  frame (nest at the origin, arena axes). A search's anchors move *monotonically towards the
  nest* if their distances to the PI origin never increase up to the first ``reset`` (the
  pseudo-code resets the anchor to the manipulation point once it has reached the nest) and
  there are at least two of them (one step towards the nest); c5 holds for a seed if some
  search of the run does so and the robot's true position comes within 0.4 D of the nest
  (D = nest-feeder distance) after the first search started and before the run ended.
* **Straightness** of a run = D / path length, the path measured over the whole run from its
  first pose (the nest centre): a straight nest-feeder line gives 1 (feeder contact happens
  a little before the centre, so a perfectly straight run gives slightly more than 1).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .legs import experiment, run_leg
from .stats import criterion, report

#: the system file of the experiment (normative name)
SYSTEM = experiment("manipulation")
ARENA = "arena"
CONTEXTUAL = "contextual"
ROI_RADIUS = 0.35  # m, spec §4.3
NEAR_NEST_SHARE = 0.4  # c5: within 0.4 x nest-feeder distance
STRAIGHTNESS_MIN = 0.75  # c7
DENSITY_BIN = 0.05  # m, spec §4.3 density maps
DENSITY_SIGMA = 0.10  # m
BASELINE_RUNS = 5  # runs 17..21 before the manipulation at 22

#: full protocol (spec §4.3): manipulation at run 22, restoration from 23, 25 runs
FULL = {"runs": 25, "remove_run": 22, "restore_run": 23}
#: shortened protocol for the test suite: 6 short runs, remove at 4, restore at 5
QUICK = {"runs": 6, "remove_run": 4, "restore_run": 5}
#: run lengths of the quick protocol (ticks): run 1 explores, the rest are memory guided
QUICK_TICKS = {"first_timeout": 3000, "timeout": 900}


# --------------------------------------------------------------------------- metrics


def leave_index(xy: np.ndarray, nest: Sequence[float], nest_radius: float) -> int:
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


def _num(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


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

    from ..plots import ArenaGeometry, episode_paths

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
        "trt": [_num(v) for v in trt],
        "outcomes": outcomes,
        "baseline": _num(base),
        "baseline_sd": _num(sd),
        "norm_trt": [_num(v) for v in normalised(trt, base)],
        "t_roi": [_num(v) for v in t_roi],
        "d_roi": [_num(v) for v in d_roi],
        "straightness": [_num(v) for v in straight],
        "missing_events": missing,
        "searches": [{"cause": s["cause"], "end": s["end"], "start_tick": s["tick"],
                      "anchors": [[float(a["x"]), float(a["y"]), a.get("cause")]
                                  for a in s["anchors"]]} for s in searches],
        "anchors_monotone": bool(monotone),
        "closest_nest": _num(closest),
    }


# --------------------------------------------------------------------------- running


def overrides(quick: bool = False) -> list[str]:
    """``--set`` overrides of the protocol (none for the full one)."""
    if not quick:
        return []
    q = QUICK
    manip = (f"[{{run: {q['remove_run']}, remove: [M1, M2]}}, "
             f"{{run: {q['restore_run']}, restore: [M1, M2]}}]")
    return [f"episodes.count={q['runs']}",
            f"episodes.first_timeout={QUICK_TICKS['first_timeout']}",
            f"episodes.timeout={QUICK_TICKS['timeout']}",
            f"processes.arena.module.params.manipulations={manip}"]


def run_seed(seed: int, outdir: str | Path, quick: bool = False) -> dict[str, Any]:
    """Run the experiment for one seed and return its metrics.

    Parameters
    ----------
    seed : int
        System seed (noise, and the placement of N1..N3 and F1..F3).
    outdir : str or Path
        The trace goes to ``outdir/manipulation_s{seed}.h5``.
    quick : bool
        The shortened protocol (:data:`QUICK`: 6 runs of at most 100 s / 30 s, removal at run
        4, restoration at 5) for the test suite; its numbers mean nothing for the paper.

    Returns
    -------
    dict
        :func:`trace_metrics` plus ``quick`` and ``wall_s`` (run time).
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    out = outdir / f"manipulation_s{seed}.h5"
    proto = QUICK if quick else FULL
    t0 = time.perf_counter()
    run_leg(SYSTEM, seed, out, overrides(quick))
    wall = time.perf_counter() - t0
    m = trace_metrics(out, proto["remove_run"], proto["restore_run"])
    m.update(quick=bool(quick), wall_s=wall)
    return m


# --------------------------------------------------------------------------- criteria


def _at(rec: dict, key: str, run: int) -> float:
    v = rec[key]
    if run < 1 or run > len(v) or v[run - 1] is None:
        return math.nan
    return float(v[run - 1])


def _ratio(a: float, b: float) -> float:
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.nan
    if b == 0:
        return math.inf if a > 0 else math.nan
    return a / b


def criteria(per_seed: Sequence[dict]) -> dict[str, dict]:
    """Evaluate the acceptance criteria c1-c7 of spec §4.3 with the §10.3 corrections.

    Parameters
    ----------
    per_seed : list of dict
        :func:`run_seed` results (the protocol's runs are read from each record).

    Returns
    -------
    dict
        Name -> criterion record (``what`` states it). ``c4`` combines the per-seed rule with
        the median trend; ``c5`` is the share of seeds with monotone anchors and a return to
        within 0.4 D of the nest; ``c6t_*`` are the §10.3 seconds version, ``c6_*`` the
        original fractions (reported).
    """
    recs = list(per_seed)
    if not recs:
        return {}
    R, S = recs[0]["remove_run"], recs[0]["restore_run"]
    last = recs[0]["runs"]
    k21 = R - 1

    def per(fn):
        return [fn(r) for r in recs]

    out: dict[str, dict] = {}
    out["c1"] = criterion(per(lambda r: _ratio(_at(r, "trt", R), r["baseline"] or math.nan)),
                          lambda v: v >= 2.0, f"TRT({R}) / baseline >= 2 (rise at manipulation)")
    out["c2"] = criterion(per(lambda r: _ratio(_at(r, "trt", S), _at(r, "trt", R))),
                          lambda v: v < 1.0, f"TRT({S}) / TRT({R}) < 1 (fall at restoration)")

    def z(r):
        sd = r["baseline_sd"]
        base = r["baseline"]
        if sd is None or base is None:
            return math.nan
        t = _at(r, "trt", S)
        return _ratio(t - base, sd)

    out["c3"] = criterion(per(z), lambda v: v > 2.0,
                          f"(TRT({S}) - baseline) / SD(baseline runs) > 2 (not yet recovered)")
    c4 = criterion(per(lambda r: _ratio(_at(r, "trt", last), _at(r, "trt", S))),
                   lambda v: v < 1.0, f"TRT({last}) / TRT({S}) < 1, and the median normalised "
                   f"TRT is non-increasing over runs {S}..{last}")
    med = [float(np.nanmedian([_at(r, "norm_trt", k) for r in recs])) for k in range(S, last + 1)]
    trend = all(b <= a for a, b in zip(med, med[1:], strict=False))
    c4.update(median_trend=med, trend_monotone=bool(trend), holds=bool(c4["holds"] and trend))
    out["c4"] = c4

    def c5(r):
        c = r["closest_nest"]
        near = c is not None and c <= NEAR_NEST_SHARE * r["nest_feeder"]
        return float(bool(r["anchors_monotone"]) and near)

    out["c5"] = criterion(per(c5), lambda v: v >= 0.5,
                          f"run {R}: search anchors move monotonically towards the nest and the "
                          f"robot comes within {NEAR_NEST_SHARE} D of the nest")
    out["c5_anchors"] = criterion(per(lambda r: float(r["anchors_monotone"])), lambda v: v >= 0.5,
                                  f"run {R}: some search has >= 2 anchors approaching the nest "
                                  "monotonically (part of c5)")
    out["c5_closest"] = criterion(
        per(lambda r: _ratio(r["closest_nest"] if r["closest_nest"] is not None else math.nan,
                             r["nest_feeder"])),
        lambda v: v <= NEAR_NEST_SHARE,
        f"run {R}: closest approach to the nest after the search started / D <= "
        f"{NEAR_NEST_SHARE} (part of c5)")
    for key, tag, unit in (("t_roi", "c6t", "seconds"), ("d_roi", "c6", "fraction of the run")):
        out[f"{tag}_rise"] = criterion(
            per(lambda r, key=key: _ratio(_at(r, key, R), _at(r, key, k21))), lambda v: v >= 2.0,
            f"ROI {unit} within {ROI_RADIUS} m of the middle pair: run {R} / run {k21} >= 2")
        out[f"{tag}_restored"] = criterion(
            per(lambda r, key=key: _ratio(_at(r, key, S), _at(r, key, k21))), lambda v: v >= 1.5,
            f"ROI {unit}: run {S} / run {k21} >= 1.5 (low-intensity search)")
        out[f"{tag}_fall"] = criterion(
            per(lambda r, key=key: _ratio(_at(r, key, last), _at(r, key, S))), lambda v: v < 1.0,
            f"ROI {unit}: run {last} / run {S} < 1")
    out["c6t"] = report("c6t_rise and c6t_restored and c6t_fall (§10.3, seconds in the ROI)",
                        None, all(out[f"c6t_{s}"]["holds"] for s in ("rise", "restored", "fall")))
    out["c6"] = report("c6_rise and c6_restored and c6_fall (§4.3 original, fractions)",
                       None, all(out[f"c6_{s}"]["holds"] for s in ("rise", "restored", "fall")))
    out["c7"] = criterion(per(lambda r: _at(r, "straightness", k21)),
                          lambda v: v >= STRAIGHTNESS_MIN,
                          f"run {k21} straightness D / path length >= {STRAIGHTNESS_MIN}")
    out["baseline"] = report("baseline TRT (s): median over seeds of mean(TRT) of the runs "
                             "before the manipulation, and median CV",
                             _num(np.nanmedian([r["baseline"] if r["baseline"] is not None
                                                else math.nan for r in recs])), None,
                             cv=_num(np.nanmedian([_ratio(r["baseline_sd"] or math.nan,
                                                          r["baseline"] or math.nan)
                                                   for r in recs])))
    return out


# --------------------------------------------------------------------------- figures


def _median_seed(per_seed: Sequence[dict]) -> dict:
    """Return the seed whose TRT(remove) / baseline is nearest the median over seeds."""
    vals = []
    for r in per_seed:
        v = _ratio(_at(r, "trt", r["remove_run"]), r["baseline"] or math.nan)
        vals.append(v if math.isfinite(v) else math.inf)
    finite = [v for v in vals if math.isfinite(v)]
    if not finite:
        return per_seed[0]
    med = float(np.median(finite))
    return per_seed[int(np.argmin([abs(v - med) for v in vals]))]


def figure9(per_seed: Sequence[dict], path: Path) -> Path:
    """Normalised TRT per run: median and IQR over seeds, each seed faintly (log scale)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = max(r["runs"] for r in per_seed)
    runs = np.arange(1, n + 1)
    y = np.full((len(per_seed), n), np.nan)
    for i, r in enumerate(per_seed):
        v = np.array([np.nan if x is None else x for x in r["norm_trt"]], dtype=float)
        y[i, :len(v)] = v
    fig, ax = plt.subplots(figsize=(7.5, 4.0))
    for row in y:
        ax.plot(runs, row, color="0.6", lw=0.6, alpha=0.35)
    with np.errstate(all="ignore"):
        q1, med, q3 = np.nanpercentile(y, [25, 50, 75], axis=0)
    ax.fill_between(runs, q1, q3, color="C0", alpha=0.3, lw=0, label="IQR over seeds")
    ax.plot(runs, med, "o-", color="C0", lw=1.8, ms=4, label="median")
    R, S = per_seed[0]["remove_run"], per_seed[0]["restore_run"]
    ax.axvline(R, color="C3", ls="--", lw=1.0, label=f"run {R}: M1, M2 removed")
    ax.axvline(S, color="C2", ls=":", lw=1.2, label=f"run {S}: restored")
    ax.axhline(1.0, color="k", lw=0.6)
    ax.set_yscale("log")
    ax.set_xlabel("run")
    ax.set_ylabel("TRT / mean(TRT of the baseline runs)")
    ax.set_title(f"Normalised task resolution time ({len(per_seed)} seeds)")
    ax.set_xticks(runs[::2] if n > 12 else runs)
    ax.legend(fontsize="small", frameon=False, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def figure8(rec: dict, path: Path) -> Path:
    """Density maps of four runs of one seed (0.05 m bins, σ = 0.1 m, unit sum)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from neurosim.trace import Trace

    from ..plots import ArenaGeometry, _draw_arena, density_grid, episode_paths

    R, S, last = rec["remove_run"], rec["restore_run"], rec["runs"]
    chosen = [R - 1, R, S, last]
    with Trace(rec["trace"]) as tr:
        geom = ArenaGeometry.from_attrs(tr.dataset_attrs(f"modules/{ARENA}"))
        episodes = tr.episodes
        paths = episode_paths(tr.ticks, tr.module(ARENA, "pose"), episodes)
        lms = tr.module(ARENA, "landmarks") if "landmarks" in tr.modules[ARENA] else None
    w, h = geom.size
    bins = round(max(w, h) / DENSITY_BIN)
    fig, axes = plt.subplots(len(chosen), 1, figsize=(7.0, 2.6 * len(chosen)))
    for ax, run in zip(np.atleast_1d(axes), chosen, strict=True):
        p = paths.get(run - 1)
        if p is None or not len(p):
            ax.set_visible(False)
            continue
        dens, xe, ye = density_grid(p[:, :2], geom.size, bins=bins, sigma=DENSITY_SIGMA)
        # unit sum (spec §4.3) rather than the plot kind's density in 1/m^2
        mass = dens * (xe[1] - xe[0]) * (ye[1] - ye[0])
        im = ax.imshow(mass.T, origin="lower", extent=(xe[0], xe[-1], ye[0], ye[-1]),
                       cmap="magma", interpolation="nearest", zorder=1)
        landmarks = lms[run - 1] if lms is not None and run - 1 < len(lms) else None
        _draw_arena(ax, geom, landmarks, on_image=True)
        trt = _at(rec, "trt", run)
        ax.set_title(f"run {run}: TRT {trt:.1f} s, {rec['outcomes'][run - 1]}", fontsize="small")
        fig.colorbar(im, ax=ax, label="share per bin", shrink=0.85, pad=0.02)
    fig.suptitle(f"Occupancy, seed {rec['seed']} ({DENSITY_BIN * 100:g} cm bins, "
                 f"\u03c3 = {DENSITY_SIGMA * 100:g} cm)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def figures(per_seed: Sequence[dict], outdir: str | Path) -> list[Path]:
    """Write Fig. 9 (all seeds) and Fig. 8 (the median-ish seed's trace) into ``outdir``.

    Fig. 8 needs that seed's trace (``trace`` in its record); it is left out if the file is
    gone.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    recs = list(per_seed)
    if not recs:
        return []
    paths = [figure9(recs, outdir / "manipulation_fig9_trt.png")]
    rec = _median_seed(recs)
    if Path(rec["trace"]).exists():
        paths.append(figure8(rec, outdir / "manipulation_fig8_density.png"))
    return paths
