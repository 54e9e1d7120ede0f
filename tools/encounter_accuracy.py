"""Encounter accuracy of the SyntheticAnt: the contextual module's encounters against the arena.

Runs shortened experiments (the first ``--runs`` runs of (a) landmark_stability.yaml and (c)
manipulation.yaml) for every seed, then compares the module's ``encounter`` events with the
ground truth in the same trace: the robot's pose ``/modules/arena/pose`` and the landmark
positions ``/modules/arena/landmarks`` (per episode).

Ground truth: a *true pass* of landmark L is a maximal stretch of ticks with the robot's centre
within ``r_det + hysteresis`` (0.35 m) of L's centre in which it came within ``r_det`` (0.30 m)
(docs/model.md §1.1); its onset is the first tick within r_det. Both are read from the trace
(the contextual module's ``memory_r_det``, ``memory_hysteresis``: the arena's, as the memory used
them).

Each ``encounter`` event (tick t, label) is matched to the true passes that contain t (the pass
stretch extended by ``--slack`` ticks after it, for the perception latency):

* *detected*: a pass of the labelled landmark, the first event of that pass; a later one in the
  same pass is a *duplicate*;
* *boundary*: no pass of the labelled landmark, but it was within r_det + hysteresis: a
  landmark 8 pixels wide can be 0.287-0.328 m away (pixel quantisation, model.md §1.4 counts the
  range estimate), so these are neither true nor false;
* *identity error*: no pass of the labelled landmark, but a pass of another one;
* *false*: identity errors plus events with no landmark within range at all;
* *missed*: a true pass without a detected event.

For every detected event: the onset latency (t minus the pass onset, ticks), and the range and
bearing errors at the event. The module's perceived landmark position p_obs (payload x, y, PI
frame) and its decoded position ``/modules/contextual/position`` give its range estimate
ρ = |p_obs − position| and its allocentric bearing; the truth is the distance and direction from
the robot's pose to the landmark at the same tick (so the bearing error includes the compass
noise, and both include the motion since the image the estimate was taken from).

Usage::

    python tools/encounter_accuracy.py --seeds 1:21 --runs 5 --workers 2 -o /tmp/enc.json
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = {"a": "landmark_stability", "c": "manipulation"}


def run_trace(key: str, seed: int, runs: int, out: Path) -> Path:
    """Run the first ``runs`` runs of experiment ``key`` for ``seed`` into ``out``."""
    import neurosim
    from neurosim.runner import run

    system = ROOT / "systems" / "experiments" / f"{EXPERIMENTS[key]}.yaml"
    spec = neurosim.load(str(system), [f"seed={seed}", f"episodes.count={runs}"])
    path = out / f"{key}_{seed}.h5"
    run(spec, path)
    return path


def passes(dist: np.ndarray, r_in: float, r_out: float) -> list[tuple[int, int, int]]:
    """True passes in one distance series: ``(first <= r_out, onset <= r_in, last <= r_out)``.

    Ticks are indices into ``dist``.
    """
    near = dist <= r_out
    out = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], near.astype(np.int8), [0]])))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        inside = np.flatnonzero(dist[a:b] <= r_in)
        if inside.size:
            out.append((int(a), int(a + inside[0]), int(b - 1)))
    return out


def _wrap_deg(x: float) -> float:
    return (x + 180.0) % 360.0 - 180.0


def score_trace(path: Path, slack: int) -> dict[str, Any]:
    """Compare the encounter events of one trace with the arena's ground truth."""
    from neurosim.trace import Trace

    with Trace(path) as tr:
        ticks = tr.ticks
        pose = tr.module("arena", "pose")
        position = tr.module("contextual", "position")
        landmarks = tr.module("arena", "landmarks")
        names = list(tr.dataset_attrs("/modules/arena/landmarks")["landmark_ids"])
        episodes = tr.episodes
        events = tr.events("encounter")
        glimpses = len(tr.events("glimpse"))
        used = tr.dataset_attrs("/modules/contextual")
    r_det = float(used["memory_r_det"])
    r_out = r_det + float(used["memory_hysteresis"])
    row = {int(t): i for i, t in enumerate(ticks)}
    c = {"passes": 0, "detected": 0, "missed": 0, "boundary": 0, "false": 0,
         "identity_errors": 0, "duplicates": 0, "glimpses": glimpses}
    latency: list[int] = []
    range_err: list[float] = []
    bearing_err: list[float] = []
    missed_closest: list[float] = []
    for ep in episodes:
        i0, i1 = row[ep["start_tick"]], row[ep["end_tick"]]
        xy = pose[i0:i1 + 1, :2]
        found: dict[tuple[str, int], int] = {}  # (landmark, pass index) -> events matched
        truth: dict[str, list[tuple[int, int, int]]] = {}
        near: dict[str, np.ndarray] = {}  # ticks within r_det + hysteresis
        for j, name in enumerate(names):
            lm = landmarks[ep["index"], j]
            if np.isnan(lm).any():
                truth[name] = []
                continue
            dist = np.hypot(*(xy - lm).T)
            truth[name] = passes(dist, r_det, r_out)
            near[name] = dist <= r_out
        c["passes"] += sum(len(v) for v in truth.values())
        for ev in (e for e in events if e["episode"] == ep["index"]):
            t = row[ev["tick"]] - i0
            label = ev["payload"]["label"]
            hits = {n: [k for k, (a, _, b) in enumerate(ps) if a <= t <= b + slack]
                    for n, ps in truth.items()}
            own = hits.get(label, [])
            if not own and label in near and near[label][t]:
                c["boundary"] += 1
                continue
            if not own:
                c["false"] += 1
                c["identity_errors"] += any(hits.values())
                continue
            key = (label, own[0])
            found[key] = found.get(key, 0) + 1
            if found[key] > 1:
                c["duplicates"] += 1
                continue
            c["detected"] += 1
            latency.append(t - truth[label][own[0]][1])
            lm = landmarks[ep["index"], names.index(label)]
            p_obs = np.array([ev["payload"]["x"], ev["payload"]["y"]])
            est = p_obs - position[i0 + t]
            true = lm - xy[t]
            range_err.append(float(np.hypot(*est) - np.hypot(*true)))
            bearing_err.append(_wrap_deg(math.degrees(math.atan2(est[1], est[0])
                                                      - math.atan2(true[1], true[0]))))
        missed = [(n, k) for n, ps in truth.items() for k in range(len(ps)) if (n, k) not in found]
        c["missed"] += len(missed)
        for n, k in missed:  # how close the robot came: a pass at 0.29-0.30 m is 7 or 8 px
            a, _, b = truth[n][k]
            lm = landmarks[ep["index"], names.index(n)]
            missed_closest.append(float(np.hypot(*(xy[a:b + 1] - lm).T).min()))
    return {**c, "latency": latency, "range_err": range_err, "bearing_err": bearing_err,
            "missed_closest": missed_closest}


def one_seed(key: str, seed: int, runs: int, slack: int, keep: str | None) -> dict[str, Any]:
    """Run and score one seed of one experiment (on a worker)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(keep) if keep else Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        return {"experiment": key, "seed": seed,
                **score_trace(run_trace(key, seed, runs, out), slack)}


def _stats(x: list[float]) -> dict[str, float | None]:
    if not x:
        return {"median": None, "p10": None, "p90": None}
    a = np.asarray(x, dtype=float)
    return {"median": float(np.median(a)), "p10": float(np.percentile(a, 10)),
            "p90": float(np.percentile(a, 90))}


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Totals of the counts and distributions of latency and errors over the seeds."""
    counts = ["passes", "detected", "missed", "boundary", "false", "identity_errors",
              "duplicates", "glimpses"]
    s: dict[str, Any] = {k: int(sum(r[k] for r in rows)) for k in counts}
    lat = [v for r in rows for v in r["latency"]]
    rng = [v for r in rows for v in r["range_err"]]
    brg = [v for r in rows for v in r["bearing_err"]]
    s["latency_ticks"] = _stats(lat)
    s["range_err_m"] = _stats(rng)
    s["abs_range_err_m"] = _stats([abs(v) for v in rng])
    s["bearing_err_deg"] = _stats(brg)
    s["abs_bearing_err_deg"] = _stats([abs(v) for v in brg])
    s["missed_closest_m"] = _stats([v for r in rows for v in r["missed_closest"]])
    return s


def _fmt(s: dict[str, Any]) -> str:
    def q(d: dict[str, float | None], f: str) -> str:
        if d["median"] is None:
            return "-"
        return f"{d['median']:{f}} [{d['p10']:{f}}, {d['p90']:{f}}]"

    return (f"passes {s['passes']}  detected {s['detected']}  missed {s['missed']}  "
            f"boundary {s['boundary']}  false {s['false']} (identity {s['identity_errors']})  "
            "duplicates "
            f"{s['duplicates']}  glimpses {s['glimpses']}\n"
            f"    latency ticks {q(s['latency_ticks'], '.0f')}  |range err| m "
            f"{q(s['abs_range_err_m'], '.3f')}  range err m {q(s['range_err_m'], '+.3f')}  "
            f"|bearing err| deg {q(s['abs_bearing_err_deg'], '.1f')}\n"
            f"    closest approach of the missed passes m {q(s['missed_closest_m'], '.3f')}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1:21", help="half-open range A:B (default 1:21)")
    ap.add_argument("--runs", type=int, default=5, help="runs (episodes) per seed (5)")
    ap.add_argument("--experiments", nargs="+", default=["a", "c"], choices=sorted(EXPERIMENTS))
    ap.add_argument("--workers", type=int, default=1, choices=[1, 2])
    ap.add_argument("--slack", type=int, default=15,
                    help="ticks after a pass an event still belongs to it (15)")
    ap.add_argument("--keep", help="directory to keep the traces in")
    ap.add_argument("-o", "--out", help="write the per-seed rows and summaries as JSON")
    a = ap.parse_args(argv)
    lo, hi = (int(v) for v in a.seeds.split(":"))
    jobs = [(k, s) for k in a.experiments for s in range(lo, hi)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.workers) as pool:
        futures = [pool.submit(one_seed, k, s, a.runs, a.slack, a.keep) for k, s in jobs]
        rows = [f.result() for f in futures]
    summary = {k: summarise([r for r in rows if r["experiment"] == k]) for k in a.experiments}
    for k, s in summary.items():
        print(f"({k}) {EXPERIMENTS[k]}, seeds {lo}-{hi - 1}, {a.runs} runs each:\n  {_fmt(s)}")
    print(f"{time.perf_counter() - t0:.0f} s")
    if a.out:
        Path(a.out).write_text(json.dumps({"args": vars(a), "summary": summary, "seeds": rows},
                                          indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
