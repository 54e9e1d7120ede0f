"""Experiment (a) metrics: the legs' per-episode rows, the readouts A/B/C, per-seed metrics."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from neurosim.trace import Trace

from ...contextual import ContextualParams
from ...contextual.params import ARENA_FACTS
from ...memory import AnswerGrid, MemoryParams, components_from, mixture_density, sample_distance
from ..stats import skewness

PEAK_SHARE = 0.05  # a4: a local maximum counts as a mode above 5 % of the global maximum
N_SAMPLES = 10_000  # secondary skewness: samples of ψ


#: per-episode datasets read from every leg: key -> (module, dataset)
_EPISODE_DATA = {"r": ("contextual", "reliability"), "t_ret": ("contextual", "t_ret"),
                 "goal": ("contextual", "goal_vectors"), "pos": ("arena", "landmarks")}


def episode_rows(legs: list[Path]) -> dict[str, Any]:
    """Concatenate the per-episode datasets and events of the legs, in run order."""
    with Trace(legs[0]) as t:  # the legs share the system: its names, arena and memory
        ids = list(t.dataset_attrs("/modules/contextual/reliability")["landmark_ids"])
        attrs = t.dataset_attrs("/modules/arena")
        used = t.dataset_attrs("/modules/contextual")  # the arena facts the memory used
        params = ContextualParams.model_validate(_contextual_params(t)).memory.model_copy(
            update={k: float(used[f"memory_{k}"]) for k in ARENA_FACTS})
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

    text = t.system_yaml
    module = None if text is None else loads(text, "trace").processes["contextual"].module
    if module is None:
        raise ValueError("the trace holds no system with a contextual module")
    return module.params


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
    rows = episode_rows(legs)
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
