r"""Experiment (b): confidence recovery versus search intensity θ (spec §4.2, Fig. 7; §10.3).

Protocol per seed (``systems/experiments/confidence_recovery.yaml``, arena C of experiment (c)):

1. runs 1-21 unmanipulated → state S21;
2. run 22 (M1, M2 removed; default θ) → state S22;
3. for each reading of θ (``dwell``: §3.1, θ the dwell time per anchor; ``reach``: our
   proposal, θ sets the anchor's step back towards the nest per fixed 8 s window, see
   :mod:`synthant.levy`) and each θ ∈ {4, 8, 16} s (``theta_fixed``: every search of the run
   uses it):

   * **low-confidence case**: run 23 from S22; the first encounter of a restored landmark
     (r ≈ 0.14 → 0.34 after the confirmation) starts a low-confidence search;
   * **missing case**: run 22 from S21; the missing middle pair starts a missing search.

Per condition: con(t) of the first search of the run that belongs to the middle pair
(``landmark`` of the ``search`` start event on a hue channel of M1 or M2), from its onset for
120 s, and T_ε, the time from its start to its end with con > ε ("confident"); ``inf`` when
it ends otherwise (odour, timeout, episode end).

Decisions
---------
* **con(t)** at search time k·dt is the module's con output of the tick t0 + k (the
  ``confidence`` group one tick later, module outputs reach their groups next tick) while the
  search runs; from its end on, the value it ended with (the ``search`` end event's ``con``:
  the ending tick already writes the mean r to the port). A search is over when it ends, so
  its con holds; the curves are resampled at the tick nearest each whole second.
* **No search** (the run never started one for the middle pair, e.g. it reached the feeder
  first, or another search was running): the condition has no curve and T_ε = NaN; such runs
  are excluded from b1's share and counted (``n_no_search``).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import legs
from .stats import criterion, report

#: the system file of experiment (b)
SYSTEM = legs.experiment("confidence_recovery")
#: dotted key of the search parameters (``--set`` prefix)
SEARCH_KEY = "processes.contextual.module.params.search"
THETAS = (4.0, 8.0, 16.0)
READINGS = ("dwell", "reach")
CASES = ("low_confidence", "missing")
MIDDLE = ("M1", "M2")
EPS = 0.6


@dataclass(frozen=True)
class Protocol:
    """Run numbers and lengths of one protocol (run = episode index + 1).

    Attributes
    ----------
    train_runs : int
        Unmanipulated runs before the removal (21).
    window : float
        Seconds of con(t) recorded from the search's onset (120).
    first_timeout, timeout : int, optional
        Episode timeouts in ticks; ``None`` keeps the system's (90000, 9000).
    """

    train_runs: int = 21
    window: float = 120.0
    first_timeout: int | None = None
    timeout: int | None = None

    @property
    def remove_run(self) -> int:
        """The run without the middle pair."""
        return self.train_runs + 1

    @property
    def restore_run(self) -> int:
        """The run with the pair restored (the low-confidence case)."""
        return self.train_runs + 2


FULL = Protocol()
#: the test suite's protocol: 2 training runs, removal in run 3, restoration in run 4, short
#: timeouts; not a measurement (the memory has seen the pair once or twice)
QUICK = Protocol(train_runs=2, window=20.0, first_timeout=4500, timeout=900)


def protocol_overrides(p: Protocol) -> list[str]:
    """``--set`` overrides that turn the system into protocol ``p``."""
    out = [f"processes.arena.module.params.manipulations=[{{run: {p.remove_run}, "
           f"remove: [{', '.join(MIDDLE)}]}}, {{run: {p.restore_run}, "
           f"restore: [{', '.join(MIDDLE)}]}}]"]
    if p.first_timeout is not None:
        out.append(f"episodes.first_timeout={p.first_timeout}")
    if p.timeout is not None:
        out.append(f"episodes.timeout={p.timeout}")
    return out


def condition_overrides(theta: float | None, reading: str = "dwell") -> list[str]:
    """``--set`` overrides of one θ condition (``None``: the model's own θ)."""
    th = "null" if theta is None else repr(float(theta))
    return [f"{SEARCH_KEY}.theta_fixed={th}", f"{SEARCH_KEY}.theta_reading={reading}"]


def condition_key(case: str, reading: str, theta: float) -> str:
    """Key of one condition in the per-seed results, e.g. ``low_confidence/reach/16``."""
    return f"{case}/{reading}/{theta:g}"


# --------------------------------------------------------------------------- running


def run_leg(seed: int, overrides: list[str], out: Path | None, *, restore: Path | None = None,
            checkpoint: Path | None = None):
    """Run one leg of experiment (b) (:func:`synthant.paper.legs.run_leg` on :data:`SYSTEM`).

    ``episodes.count`` in ``overrides`` ends the leg; a state saved when that last episode
    ended continues with the next episode's start (episode reset, ``on_episode_start``: the
    arena's manipulation, the memory's new run).
    """
    return legs.run_leg(SYSTEM, seed, out, overrides, checkpoint=checkpoint, restore=restore)


def run_seed(seed: int, outdir: str | Path, quick: bool = False, *,
             overrides: list[str] | tuple[str, ...] = ()) -> dict[str, Any]:
    """Run experiment (b) for one seed; traces and states under ``outdir``.

    Parameters
    ----------
    seed : int
        System seed (arena layout, noise, search streams).
    outdir : str or Path
        The traces (``runs.h5``, ``run22.h5``, one per condition) and states go to
        ``outdir/confidence_recovery_s{seed}/`` (seeds may share ``outdir``, e.g. on Dask).
    quick : bool
        The test suite's shortened protocol (:data:`QUICK`).
    overrides : list of str
        Extra ``--set`` overrides for every leg (a model variant; recorded in the result).

    Returns
    -------
    dict
        Plain JSON data: ``seed``, ``quick``, ``protocol``, ``curve_t`` (s), ``wall_s`` and
        ``conditions``: :func:`condition_key` → :func:`extract_search` record (plus ``case``,
        ``reading``, ``theta``).
    """
    t_start = time.perf_counter()
    p = QUICK if quick else FULL
    out = Path(outdir) / f"confidence_recovery_s{seed}"
    out.mkdir(parents=True, exist_ok=True)
    base = protocol_overrides(p) + list(overrides)
    s_train, s_removed = out / f"state_run{p.train_runs}.pkl", out / f"state_run{p.remove_run}.pkl"
    run_leg(seed, base + [f"episodes.count={p.train_runs}"], out / "runs.h5",
            checkpoint=s_train)
    run_leg(seed, base + [f"episodes.count={p.remove_run}"], out / f"run{p.remove_run}.h5",
            restore=s_train, checkpoint=s_removed)
    conditions: dict[str, Any] = {}
    for case in CASES:
        state, count = (s_removed, p.restore_run) if case == "low_confidence" else (
            s_train, p.remove_run)
        for reading in READINGS:
            for theta in THETAS:
                key = condition_key(case, reading, theta)
                trace = out / f"{key.replace('/', '_')}.h5"
                run_leg(seed, base + [f"episodes.count={count}"]
                        + condition_overrides(theta, reading), trace, restore=state)
                rec = search_from_trace(trace, episode=count - 1, window=p.window)
                conditions[key] = {"case": case, "reading": reading, "theta": theta, **rec}
    return {"seed": int(seed), "quick": bool(quick), "protocol": asdict(p),
            "overrides": list(overrides),
            "curve_t": list(range(int(p.window) + 1)), "wall_s": time.perf_counter() - t_start,
            "conditions": conditions}


# --------------------------------------------------------------------------- extraction


def middle_channels(landmark_ids, landmark_hue_deg, channel_hue_deg,
                    names=MIDDLE) -> list[int]:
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


def extract_search(ticks, con, events: list[dict[str, Any]], episode: int, channels,
                   dt: float, window: float = 120.0, eps: float = EPS) -> dict[str, Any]:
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
        "t_eps": (te - t0) * dt if confident else None,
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


# --------------------------------------------------------------------------- criteria


def t_eps_values(per_seed: list[dict[str, Any]], key: str) -> np.ndarray:
    """T_ε per seed for one condition: s, ``inf`` never, NaN without a search."""
    out = []
    for s in per_seed:
        c = s["conditions"].get(key)
        if c is None or not c["searched"]:
            out.append(math.nan)
        else:
            out.append(math.inf if c["t_eps"] is None else float(c["t_eps"]))
    return np.array(out, dtype=float)


def curves(per_seed: list[dict[str, Any]], key: str) -> np.ndarray:
    """con(t) curves of one condition, seeds × samples (seeds without a search left out)."""
    rows = [s["conditions"][key]["curve"] for s in per_seed
            if key in s["conditions"] and s["conditions"][key]["searched"]]
    return np.array(rows, dtype=float).reshape(len(rows), -1)


def _median(x: np.ndarray) -> float:
    x = x[~np.isnan(x)]
    return float(np.median(x)) if x.size else math.nan


def _json(x: float) -> float | str | None:
    return None if math.isnan(x) else ("inf" if math.isinf(x) else float(x))


def mann_whitney_less(a, b) -> float:
    """One-sided Mann-Whitney p for "a tends to be smaller than b" (NaN dropped, ∞ ranks last).

    ∞ (never) is replaced by a value above every finite one: ranks are all the test uses.
    """
    from scipy.stats import mannwhitneyu

    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    a, b = a[~np.isnan(a)], b[~np.isnan(b)]
    if a.size == 0 or b.size == 0:
        return math.nan
    fin = np.concatenate([a, b])
    big = (np.max(fin[np.isfinite(fin)]) + 1.0) * 10.0 if np.isfinite(fin).any() else 1.0
    a, b = np.where(np.isinf(a), big, a), np.where(np.isinf(b), big, b)
    return float(mannwhitneyu(a, b, alternative="less").pvalue)


def _b1(per_seed, case: str, reading: str) -> dict[str, Any]:
    per_theta, holds = {}, True
    for th in THETAS:
        key = condition_key(case, reading, th)
        t = t_eps_values(per_seed, key)
        searched = t[~np.isnan(t)]
        share = criterion(searched, lambda x: math.isfinite(x), "T_eps finite", share=0.9,
                          median_test=False)
        c = curves(per_seed, key)
        med = np.median(c, axis=0) if c.size else np.array([math.nan])
        rises = bool(c.size and med[-1] - med[0] > 1e-6)  # float32 trace vs float64 end
        ok = share["holds"] and rises
        holds &= ok
        per_theta[f"{th:g}"] = {"share_finite": share["share"], "n_searched": int(searched.size),
                                "n_no_search": int(np.isnan(t).sum()),
                                "median_con_start": _json(float(med[0])),
                                "median_con_end": _json(float(med[-1])), "rises": rises,
                                "holds": bool(ok)}
    return report(f"b1 [{case}, {reading}]: median con(t) rises and T_eps finite in >= 90 % "
                  "of the searched runs, for every theta", per_theta, bool(holds))


def _b2(per_seed, case: str, reading: str) -> dict[str, Any]:
    t = {th: t_eps_values(per_seed, condition_key(case, reading, th)) for th in THETAS}
    med = {th: _median(v) for th, v in t.items()}
    t1, t2, t3 = THETAS
    ordered = bool(med[t3] < med[t2] < med[t1])
    p = mann_whitney_less(t[t3], t[t1])
    holds = ordered and math.isfinite(p) and p < 0.05
    return report(f"b2 [{case}, {reading}] (reported, not required): median T_eps(16) < "
                  "T_eps(8) < T_eps(4) and one-sided Mann-Whitney T_eps(16) < T_eps(4), p < 0.05",
                  {f"{th:g}": _json(m) for th, m in med.items()}, bool(holds),
                  ordered=ordered, p_mann_whitney=None if math.isnan(p) else p, required=False)


def criteria(per_seed: list[dict[str, Any]]) -> dict[str, Any]:
    """b1 and b2 (spec §4.2, §10.3) for every case × reading of θ.

    ``b1`` is the spec's scenario (low-confidence case, θ as dwell time, §3.1); the other
    combinations are reported as ``b1[case/reading]``. ``b2`` is reported, not required
    (§10.3), for all four.
    """
    out: dict[str, Any] = {}
    for case in CASES:
        for reading in READINGS:
            out[f"b1[{case}/{reading}]"] = _b1(per_seed, case, reading)
            out[f"b2[{case}/{reading}]"] = _b2(per_seed, case, reading)
    out["b1"] = out["b1[low_confidence/dwell]"]
    return out


# --------------------------------------------------------------------------- figures


def figures(per_seed: list[dict[str, Any]], outdir: str | Path) -> list[Path]:
    """Fig. 7: median con(t) with its IQR per θ, one panel per reading × case."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    t = np.asarray(per_seed[0]["curve_t"], dtype=float) if per_seed else np.zeros(1)
    fig, axes = plt.subplots(len(READINGS), len(CASES), figsize=(10, 7), sharex=True,
                             sharey=True, squeeze=False)
    colours = dict(zip(THETAS, ("tab:blue", "tab:orange", "tab:green"), strict=True))
    for i, reading in enumerate(READINGS):
        for j, case in enumerate(CASES):
            ax = axes[i][j]
            for th in THETAS:
                key = condition_key(case, reading, th)
                c = curves(per_seed, key)
                if not c.size:
                    continue
                q1, med, q3 = np.percentile(c, [25, 50, 75], axis=0)
                tm = _median(t_eps_values(per_seed, key))
                ax.plot(t[: med.size], med, color=colours[th],
                        label=f"θ = {th:g} s (n = {len(c)}, median T_ε = {tm:.1f} s)")
                ax.fill_between(t[: med.size], q1, q3, color=colours[th], alpha=0.2, lw=0)
            ax.axhline(EPS, color="k", ls=":", lw=1)
            ax.set_title(f"{case.replace('_', '-')} case, θ as {reading}")
            ax.set_ylim(0.0, 1.0)
            ax.legend(fontsize=7, loc="lower right")
            if i == len(READINGS) - 1:
                ax.set_xlabel("time from search onset (s)")
            if j == 0:
                ax.set_ylabel("con(t), median and IQR")
    fig.suptitle(f"Confidence recovery versus search intensity θ ({len(per_seed)} seeds)")
    fig.tight_layout()
    path = out / "fig7_confidence_recovery.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return [path]


def main(argv: list[str] | None = None) -> int:
    """``python -m synthant.paper.confidence_recovery SEED ... -o DIR [--quick] [--set K=V]``."""
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds", type=int, nargs="+")
    ap.add_argument("-o", "--outdir", required=True)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="extra override for every leg (a model variant)")
    a = ap.parse_args(argv)
    out = Path(a.outdir)
    per_seed = []
    for s in a.seeds:
        r = run_seed(s, out, quick=a.quick, overrides=a.overrides)
        (out / f"confidence_recovery_s{s}" / "result.json").write_text(json.dumps(r))
        per_seed.append(r)
        print(f"seed {s}: {r['wall_s']:.1f} s", flush=True)
    crit = criteria(per_seed)
    (out / "criteria.json").write_text(json.dumps(crit, indent=1))
    figures(per_seed, out)
    print(json.dumps(crit, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
