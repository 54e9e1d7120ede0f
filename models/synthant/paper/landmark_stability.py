"""Experiment (a): landmark stability learning (spec §4.1, Table I, Fig. 6; corrections §10).

Protocol (``systems/experiments/landmark_stability.yaml``): training runs without manipulation
until all ten landmarks have been met (at least 10 runs, at most 20, §4.1 step 1), then 10 test
runs with L1..L9 re-placed before each. The training is run in legs: runs 1..10, then one run
at a time while a landmark is still unseen; the test phase is one more leg whose displacement
and route-noise schedule are moved to start after the training actually run.

Readouts A, B and C (after the training, after test run 5, after test run 10) read the
per-episode datasets of the contextual module (r, t_ret and L → feeder per landmark) and the
landmark positions of the arena: V_L = (current nest → L) + (G_goal − P_L), one mixture
component per landmark (eq. 10, weight t_ret,L / Σ t_ret, variances f(r_L)).
"""

from __future__ import annotations

import csv
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from neurosim.trace import Trace

from ..contextual import ContextualParams
from ..memory import AnswerGrid, MemoryParams, components_from, mixture_density, sample_distance
from .legs import experiment, run_leg
from .stats import criterion, report, skewness

NAME = "landmark_stability"
STABLE = "L10"
N_TRAIN, MAX_TRAIN, N_TEST = 10, 20, 10
QUICK = {"n_train": 3, "max_train": 3, "n_test": 2}  # the test-suite version
ANGLE_TOL_DEG, DIST_TOL = 15.0, 0.15  # a3, a4
PEAK_SHARE = 0.05  # a4: a local maximum counts as a mode above 5 % of the global maximum
N_SAMPLES = 10_000  # secondary skewness: samples of ψ


def _phase(total: int, from_run: int, noise_runs: int) -> list[str]:
    """Return a leg's overrides: stop after run ``total``, displace from ``from_run`` on.

    Training route noise covers the first ``noise_runs`` runs.
    """
    return [f"episodes.count={total}",
            f"processes.arena.module.params.manipulations.0.from_run={from_run}",
            f"processes.contextual.module.params.route_noise.training_runs={noise_runs}"]


def _seen(trace: Path) -> set[str]:
    with Trace(trace) as t:
        return {e["payload"]["label"] for e in t.events("encounter")}


def run_seed(seed: int, outdir: str | Path, quick: bool = False) -> dict[str, Any]:
    """Run experiment (a) for one seed and return its metrics (see :func:`metrics`).

    Traces ``outdir/landmark_stability_s{seed}_{leg}.h5`` (legs ``train``, ``train11`` ...,
    ``test``); checkpoints are deleted once the next leg has started from them.
    """
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    n_train, max_train, n_test = ((QUICK["n_train"], QUICK["max_train"], QUICK["n_test"])
                                  if quick else (N_TRAIN, MAX_TRAIN, N_TEST))
    system = experiment(NAME)
    stem = out / f"{NAME}_s{seed}"
    never = max_train + n_test + 1  # no displacement during the training legs
    legs, seen = [], set()
    ckpt = Path(f"{stem}_train.ckpt")
    trace = Path(f"{stem}_train.h5")
    run_leg(system, seed, trace, _phase(n_train, never, max_train), checkpoint=ckpt)
    legs.append(trace)
    seen |= _seen(trace)
    names = _landmark_names(trace)
    while not set(names) <= seen and n_train < max_train:
        n_train += 1
        trace, nxt = Path(f"{stem}_train{n_train}.h5"), Path(f"{stem}_train{n_train}.ckpt")
        run_leg(system, seed, trace, _phase(n_train, never, max_train),
                checkpoint=nxt, restore=ckpt)
        ckpt.unlink()
        ckpt = nxt
        legs.append(trace)
        seen |= _seen(trace)
    trace = Path(f"{stem}_test.h5")
    run_leg(system, seed, trace, _phase(n_train + n_test, n_train + 1, n_train),
            restore=ckpt)
    ckpt.unlink()
    legs.append(trace)
    m = metrics(legs, n_train, n_test)
    m.update(seed=seed, traces=[str(p) for p in legs], all_seen_in_training=set(names) <= seen,
             seen_in_training=len(set(names) & seen))
    return m


def _landmark_names(trace: Path) -> list[str]:
    with Trace(trace) as t:
        return list(t.dataset_attrs("/modules/arena/landmarks")["landmark_ids"])


#: per-episode datasets read from every leg: key -> (module, dataset)
_EPISODE_DATA = {"r": ("contextual", "reliability"), "t_ret": ("contextual", "t_ret"),
                 "goal": ("contextual", "goal_vectors"), "pos": ("arena", "landmarks")}


def _episode_rows(legs: list[Path]) -> dict[str, Any]:
    """Concatenate the per-episode datasets and events of the legs, in run order."""
    with Trace(legs[0]) as t:  # the legs share the system: its names, arena and memory
        ids = list(t.dataset_attrs("/modules/contextual/reliability")["landmark_ids"])
        attrs = t.dataset_attrs("/modules/arena")
        params = ContextualParams.model_validate(_contextual_params(t)).memory
        dt = t.dt
    data: dict[str, list] = {k: [] for k in _EPISODE_DATA}
    outcome, ticks, violating = [], [], []
    for path in legs:
        with Trace(path) as t:
            for key, (module, name) in _EPISODE_DATA.items():
                data[key].append(t.module(module, name))
            outcome += [e["outcome"] for e in t.episodes]
            ticks += [int(e["end_tick"] - e["start_tick"]) for e in t.episodes]
            # violating encounters (d > d_thr, eq. 12) and missing landmarks (d = 1)
            violating += [e for e in t.events() if e["kind"] == "missing" or (
                e["kind"] == "encounter" and e["payload"]["d"] is not None
                and e["payload"]["d"] > params.d_thr)]
    return {**{k: np.concatenate(v) for k, v in data.items()}, "outcome": outcome,
            "ticks": ticks, "violating": violating, "ids": ids, "attrs": attrs,
            "memory": params, "dt": dt}


def _contextual_params(t: Trace) -> dict[str, Any]:
    from neurosim.spec import loads

    spec = loads(t.system_yaml, "trace")
    return spec.processes["contextual"].module.params


def readout(rows: dict[str, Any], run: int) -> dict[str, Any]:
    """Compute the §4.1 readout after ``run`` (1-based): Table I, the mixture, its statistics."""
    k = run - 1
    nest = np.asarray(rows["attrs"]["nest"], dtype=float)
    feeder = np.asarray(rows["attrs"]["feeder"], dtype=float)
    mp: MemoryParams = rows["memory"]
    ids, vecs, rs, ts = [], [], [], []
    table = []
    for j, name in enumerate(rows["ids"]):
        g = rows["goal"][k, j]
        r = float(rows["r"][k, j])
        t_ret = float(rows["t_ret"][k, j])
        if not np.all(np.isfinite(g)):
            table.append({"id": name, "distance": None, "angle_deg": None,
                          "r": r if math.isfinite(r) else None,
                          "t_ret": t_ret if math.isfinite(t_ret) else None})
            continue
        v = rows["pos"][k, j] - nest + g
        ids.append(name)
        vecs.append(v)
        rs.append(r)
        ts.append(t_ret)
        table.append({"id": name, "distance": float(np.hypot(*v)),
                      "angle_deg": float(np.degrees(math.atan2(v[1], v[0])) % 360.0),
                      "r": r, "t_ret": t_ret})
    comps = components_from(vecs, rs, ts, mp)
    grid = AnswerGrid.from_params(mp)
    true = feeder - nest
    res: dict[str, Any] = {"run": run, "table": table, "n_components": len(comps)}
    if not comps:
        return res
    dens = mixture_density(comps, grid)
    i, q = np.unravel_index(int(np.argmax(dens)), dens.shape)
    gamma, psi = float(grid.gamma[i]), float(grid.psi[q])
    true_ang = math.atan2(true[1], true[0])
    ang_err = abs((math.degrees(gamma - true_ang) + 180.0) % 360.0 - 180.0)
    peaks = [c.peak for c in comps]
    rng = np.random.default_rng(run)  # fixed: the sample is a statistic of the readout
    for row, c in zip([t for t in table if t["distance"] is not None], comps, strict=True):
        row["peak"] = c.peak
    res.update(
        mode_angle_deg=math.degrees(gamma) % 360.0, mode_distance=psi,
        angle_error_deg=ang_err, distance_error=abs(psi - float(np.hypot(*true))) / float(
            np.hypot(*true)),
        modes=count_modes(dens), dominant=ids[int(np.argmax(peaks))],
        skew_peaks=skewness(peaks),
        skew_samples=skewness(sample_distance(comps, N_SAMPLES, rng)),
        skew_grid=skewness(dens), density=dens,
        grid_angles_deg=np.degrees(grid.gamma), grid_distances=grid.psi)
    return res


def count_modes(dens: np.ndarray, share: float = PEAK_SHARE) -> int:
    """Count the local maxima of a grid density (angle axis 0, periodic) above share·max."""
    d = np.asarray(dens, dtype=float)
    pad = np.pad(d, ((1, 1), (0, 0)), mode="wrap")
    pad = np.pad(pad, ((0, 0), (1, 1)), mode="constant", constant_values=-np.inf)
    core = pad[1:-1, 1:-1]
    is_max = np.ones_like(d, dtype=bool)
    for da in (-1, 0, 1):
        for dp in (-1, 0, 1):
            if da or dp:
                nb = pad[1 + da:pad.shape[0] - 1 + da, 1 + dp:pad.shape[1] - 1 + dp]
                is_max &= core >= nb
    peaks = d[is_max]
    # plateaus of equal values count once per connected run at most: a tolerance of ties is
    # enough here (Gaussian mixtures have no plateaus above the threshold)
    return int(np.sum(peaks >= share * d.max()))


def metrics(legs: list[Path], n_train: int, n_test: int) -> dict[str, Any]:
    """Per-seed metrics of experiment (a) from its leg traces."""
    rows = _episode_rows(legs)
    ids = rows["ids"]
    runs = {"A": n_train, "B": n_train + n_test // 2, "C": n_train + n_test}
    reads = {k: readout(rows, run) for k, run in runs.items()}
    final = rows["r"][runs["C"] - 1]
    r = {name: (float(v) if math.isfinite(v) else None) for name, v in zip(ids, final,
                                                                         strict=True)}
    # a6: every violating encounter (or missing landmark) lowers r (r = 0 stays 0)
    drops = [v["payload"]["r_after"] < v["payload"]["r_before"] or v["payload"]["r_before"]
             < 1e-12 for v in rows["violating"]]
    n_viol = {name: 0 for name in ids}
    for v in rows["violating"]:
        if v["payload"]["label"] in n_viol:
            n_viol[v["payload"]["label"]] += 1
    out = {
        "n_train": n_train, "n_test": n_test, "landmark_ids": ids, "r_final": r,
        "r_per_run": [[None if not math.isfinite(x) else float(x) for x in row]
                      for row in rows["r"]],
        "violations": n_viol, "violation_drops": float(np.mean(drops)) if drops else None,
        "run_seconds": [t * rows["dt"] for t in rows["ticks"]], "outcomes": rows["outcome"],
        "readouts": {k: {kk: vv for kk, vv in v.items()
                         if kk not in ("density", "grid_angles_deg", "grid_distances")}
                     for k, v in reads.items()},
    }
    return out


# ------------------------------------------------------------------------------ criteria


def _r(m: dict, name: str) -> float:
    v = m["r_final"].get(name)
    return 1.0 if v is None else v  # never met: r is still its initial 1


def _unstable(m: dict) -> list[float]:
    return [_r(m, n) for n in m["landmark_ids"] if n != STABLE]


def _read(m: dict, k: str, key: str) -> float:
    v = m["readouts"][k].get(key)
    return math.nan if v is None else float(v)


def _within(m: dict, k: str) -> float:
    """1 if readout k's mode is within 15° and 15 % of the true nest→feeder vector."""
    a, d = _read(m, k, "angle_error_deg"), _read(m, k, "distance_error")
    return float(a <= ANGLE_TOL_DEG and d <= DIST_TOL) if math.isfinite(a) else math.nan


def criteria(per_seed: list[dict[str, Any]]) -> dict[str, Any]:
    """Criteria a1-a6 of spec §4.1 (with the §10.3 tie rule for a1)."""
    r10 = [_r(m, STABLE) for m in per_seed]
    top = [float(_r(m, STABLE) > max(_unstable(m))) for m in per_seed]  # a tie is a failure
    uns_max = [max(_unstable(m)) for m in per_seed]
    uns_med = [float(np.median(_unstable(m))) for m in per_seed]
    ratio = [_r(m, STABLE) / max(float(np.median(_unstable(m))), 1e-12) for m in per_seed]
    a3_mode = [_within(m, "C") for m in per_seed]
    a3_dom = [float(m["readouts"]["C"].get("dominant") == STABLE) for m in per_seed]
    a4 = [_within(m, "A") * float(m["readouts"]["A"].get("modes") == 1) for m in per_seed]
    sk = {k: [_read(m, k, "skew_peaks") for m in per_seed] for k in "ABC"}
    order = [float(a < c) for a, c in zip(sk["A"], sk["C"], strict=True)]
    drops = [m["violation_drops"] if m["violation_drops"] is not None else math.nan
             for m in per_seed]
    med = {k: float(np.nanmedian(v)) if v else math.nan for k, v in sk.items()}
    seen = [float(m["all_seen_in_training"]) for m in per_seed]
    return {
        "a1": criterion(r10, lambda x: x >= 0.8, "r_L10 >= 0.8 after test run 10"),
        "a1_top": criterion(top, lambda x: x == 1.0, "r_L10 strictly the highest r "
                            "(in >= 90 % of seeds; a tie fails)", share=0.9, median_test=False),
        "a2": criterion(uns_max, lambda x: x < 0.3, "all nine unstable landmarks r < 0.3"),
        "a2_median": criterion(uns_med, lambda x: x <= 0.15, "median r of the unstable <= 0.15"),
        "a2_ratio": criterion(ratio, lambda x: x >= 5.0, "r_L10 / median(r_unstable) >= 5"),
        "a3": criterion(a3_mode, lambda x: x == 1.0, "readout C: mixture mode within 15 deg "
                        "and 15 % of the true nest->feeder vector", median_test=False),
        "a3_dominant": criterion(a3_dom, lambda x: x == 1.0, "readout C: the largest "
                                 "component peak is L10's", median_test=False),
        "a4": criterion(a4, lambda x: x == 1.0, "readout A: unimodal, mode within 15 deg and "
                        "15 %", median_test=False),
        "a5": report("primary skewness g1 of the peak heights: median A < B < C, A < C in "
                     ">= 80 % of seeds", {"A": med["A"], "B": med["B"], "C": med["C"],
                                          "A<C share": float(np.mean(order))},
                     bool(med["A"] < med["B"] < med["C"] and np.mean(order) >= 0.8)),
        "a5_secondary": report("secondary skewness (median): of 1e4 samples of psi, of the "
                               "grid values", {k: {"samples": float(np.nanmedian(
                                   [_read(m, k, "skew_samples") for m in per_seed])),
                                   "grid": float(np.nanmedian(
                                       [_read(m, k, "skew_grid") for m in per_seed]))}
                                   for k in "ABC"}, None),
        "a6": criterion(drops, lambda x: x == 1.0, "every violating encounter lowers r "
                        "(Rule B's 1/(k+1) is a unit test)", share=1.0, median_test=False),
        "training": report("all 10 landmarks met in training (share of seeds), training runs "
                           "needed (median, max)", {"share": float(np.mean(seen)),
                                                    "median": float(np.median(
                                                        [m["n_train"] for m in per_seed])),
                                                    "max": int(max(m["n_train"]
                                                                   for m in per_seed))},
                           None),
    }


# ------------------------------------------------------------------------------ figures


def table_rows(per_seed: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Table I for every seed and readout: seed, readout, id, Distance, Angle, r, t_ret."""
    rows = []
    for m in per_seed:
        for k in "ABC":
            for row in m["readouts"][k]["table"]:
                rows.append({"seed": m["seed"], "readout": k, **row})
    return rows


def figures(per_seed: list[dict[str, Any]], outdir: str | Path) -> list[Path]:
    """Table I (CSV, every seed), Fig. 6 surfaces A/B/C of the median seed, skewness per seed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    table = out / "table1.csv"
    rows = table_rows(per_seed)
    with open(table, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["seed", "readout", "id", "distance", "angle_deg", "r",
                                          "t_ret", "peak"], extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    paths.append(table)

    # Fig. 6: the surfaces of the seed whose readout-C skewness is the median one, recomputed
    # from its traces (the per-seed metrics stay small)
    sc = [_read(m, "C", "skew_peaks") for m in per_seed]
    done = [m for m, x in zip(per_seed, sc, strict=True) if math.isfinite(x)
            and all(Path(p).exists() for p in m.get("traces", []))]
    if done:
        m = sorted(done, key=lambda m: _read(m, "C", "skew_peaks"))[len(done) // 2]
        rows = _episode_rows([Path(p) for p in m["traces"]])
        fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), constrained_layout=True)
        for ax, k in zip(axes, "ABC", strict=True):
            rd = readout(rows, m["readouts"][k]["run"])
            if "density" not in rd:
                ax.set_axis_off()
                continue
            ax.imshow(rd["density"].T, origin="lower", aspect="auto", cmap="viridis",
                      extent=(0, 360, 0, float(rd["grid_distances"][-1])))
            ax.plot(rd["mode_angle_deg"], rd["mode_distance"], "r+", ms=10)
            ax.set_title(f"{k}: after run {rd['run']}, g1 = {rd['skew_peaks']:.2f}")
            ax.set_xlabel("angle to feeder (deg)")
            ax.set_ylabel("distance (m)")
        fig.suptitle(f"Fig. 6 — memory answer per landmark (seed {m['seed']})")
        paths.append(_save(fig, out / "fig6_surfaces.png"))

    fig, ax = plt.subplots(figsize=(5, 3.5), constrained_layout=True)
    data = [[_read(m, k, "skew_peaks") for m in per_seed] for k in "ABC"]
    data = [[x for x in col if math.isfinite(x)] for col in data]
    ax.boxplot(data, tick_labels=["A", "B", "C"])
    ax.axhline(8.0 / 3.0, ls=":", c="grey", lw=1)
    ax.set_ylabel("skewness g1 of peak heights")
    ax.set_title(f"Fig. 6 skewness over {len(per_seed)} seeds")
    paths.append(_save(fig, out / "fig6_skewness.png"))

    # r per landmark from the end of the training (0) through the test runs (1..n_test): the
    # seeds' training phases differ in length (10-20 runs), their test phases do not
    fig, ax = plt.subplots(figsize=(6, 3.5), constrained_layout=True)
    ids = per_seed[0]["landmark_ids"]
    n_test = per_seed[0]["n_test"]
    for j, name in enumerate(ids):
        curves = np.array([[np.nan if row[j] is None else row[j]
                            for row in m["r_per_run"][m["n_train"] - 1:]]
                           for m in per_seed if m["n_test"] == n_test], dtype=float)
        with warnings.catch_warnings():  # a landmark never met has no median: a gap
            warnings.simplefilter("ignore", RuntimeWarning)
            med = np.nanmedian(curves, axis=0)
        stable = name == STABLE
        ax.plot(np.arange(n_test + 1), med, lw=2.5 if stable else 1, c="C3" if stable else "C0",
                alpha=1 if stable else 0.5, label=name if stable else None)
    ax.set_xlabel("test run (0: end of training)")
    ax.set_ylabel("median r over seeds")
    ax.legend()
    ax.set_title("reliability per landmark (L1..L9 blue)")
    paths.append(_save(fig, out / "fig6_reliability.png"))
    return paths


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
