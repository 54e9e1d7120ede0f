"""Experiment (a) acceptance criteria a1-a6 (model.md §4.1, §10.3) over the per-seed metrics."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..stats import criterion, report
from .protocol import STABLE

ANGLE_TOL_DEG, DIST_TOL = 15.0, 0.15  # a3, a4


def _r(m: dict, name: str) -> float:
    v = m["r_final"].get(name)
    return 1.0 if v is None else v  # never met: r is still its initial 1


def _unstable(m: dict) -> list[float]:
    return [_r(m, n) for n in m["landmark_ids"] if n != STABLE]


def readout_value(m: dict, k: str, key: str) -> float:
    """Return ``key`` of readout ``k`` (A, B or C) of a per-seed record, NaN if absent."""
    v = m["readouts"][k].get(key)
    return math.nan if v is None else float(v)


def _within(m: dict, k: str) -> float:
    """1 if readout k's mode is within 15° and 15 % of the true nest→feeder vector."""
    a, d = readout_value(m, k, "angle_error_deg"), readout_value(m, k, "distance_error")
    return float(a <= ANGLE_TOL_DEG and d <= DIST_TOL) if math.isfinite(a) else math.nan


def criteria(per_seed: list[dict[str, Any]]) -> dict[str, Any]:
    """Criteria a1-a6 of docs/model.md §4.1 (with the §10.3 tie rule for a1)."""
    r10 = [_r(m, STABLE) for m in per_seed]
    top = [float(_r(m, STABLE) > max(_unstable(m))) for m in per_seed]  # a tie is a failure
    uns_max = [max(_unstable(m)) for m in per_seed]
    uns_med = [float(np.median(_unstable(m))) for m in per_seed]
    ratio = [_r(m, STABLE) / max(float(np.median(_unstable(m))), 1e-12) for m in per_seed]
    a3_mode = [_within(m, "C") for m in per_seed]
    a3_dom = [float(m["readouts"]["C"].get("dominant") == STABLE) for m in per_seed]
    a4 = [_within(m, "A") * float(m["readouts"]["A"].get("modes") == 1) for m in per_seed]
    sk = {k: [readout_value(m, k, "skew_peaks") for m in per_seed] for k in "ABC"}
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
                                   [readout_value(m, k, "skew_samples") for m in per_seed])),
                                   "grid": float(np.nanmedian(
                                       [readout_value(m, k, "skew_grid") for m in per_seed]))}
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
