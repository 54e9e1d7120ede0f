"""Experiment (a) acceptance criteria a1-a6 (model.md §4.1, §10.3) over the per-seed metrics."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..stats import criterion, passes, report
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


def _drops(m: dict) -> float:
    return m["violation_drops"] if m["violation_drops"] is not None else math.nan


def _one(x: float) -> bool:
    return x == 1.0


#: the per-seed value and test of every criterion a seed passes or fails by itself: name ->
#: (value(record), test(value)); :func:`criteria` and :func:`seed_passes` both use them
SEED_TESTS: dict[str, tuple[Callable[[dict], float], Callable[[float], bool]]] = {
    "a1": (lambda m: _r(m, STABLE), lambda x: x >= 0.8),
    "a1_top": (lambda m: float(_r(m, STABLE) > max(_unstable(m))), _one),  # a tie fails
    "a2": (lambda m: max(_unstable(m)), lambda x: x < 0.3),
    "a2_median": (lambda m: float(np.median(_unstable(m))), lambda x: x <= 0.15),
    "a2_ratio": (lambda m: _r(m, STABLE) / max(float(np.median(_unstable(m))), 1e-12),
                 lambda x: x >= 5.0),
    "a3": (lambda m: _within(m, "C"), _one),
    "a3_dominant": (lambda m: float(m["readouts"]["C"].get("dominant") == STABLE), _one),
    "a4": (lambda m: _within(m, "A") * float(m["readouts"]["A"].get("modes") == 1), _one),
    # a5's per-seed part: readout A's skewness below C's
    "a5": (lambda m: float(readout_value(m, "A", "skew_peaks")
                           < readout_value(m, "C", "skew_peaks")), _one),
    "a6": (_drops, _one),
}


def seed_passes(m: dict[str, Any]) -> dict[str, bool]:
    """Whether one seed's record passes each criterion of :data:`SEED_TESTS`."""
    return {name: passes(value(m), test) for name, (value, test) in SEED_TESTS.items()}


def _values(per_seed: list[dict[str, Any]], name: str) -> list[float]:
    return [SEED_TESTS[name][0](m) for m in per_seed]


def _criterion(per_seed: list[dict[str, Any]], name: str, what: str,
               **kw: Any) -> dict[str, Any]:
    return criterion(_values(per_seed, name), SEED_TESTS[name][1], what, **kw)


def criteria(per_seed: list[dict[str, Any]]) -> dict[str, Any]:
    """Criteria a1-a6 of docs/model.md §4.1 (with the §10.3 tie rule for a1)."""
    sk = {k: [readout_value(m, k, "skew_peaks") for m in per_seed] for k in "ABC"}
    order = _values(per_seed, "a5")
    med = {k: float(np.nanmedian(v)) if v else math.nan for k, v in sk.items()}
    seen = [float(m["all_seen_in_training"]) for m in per_seed]
    return {
        "a1": _criterion(per_seed, "a1", "r_L10 >= 0.8 after test run 10"),
        "a1_top": _criterion(per_seed, "a1_top", "r_L10 strictly the highest r "
                             "(in >= 90 % of seeds; a tie fails)", share=0.9,
                             median_test=False),
        "a2": _criterion(per_seed, "a2", "all nine unstable landmarks r < 0.3"),
        "a2_median": _criterion(per_seed, "a2_median", "median r of the unstable <= 0.15"),
        "a2_ratio": _criterion(per_seed, "a2_ratio", "r_L10 / median(r_unstable) >= 5"),
        "a3": _criterion(per_seed, "a3", "readout C: mixture mode within 15 deg and 15 % of "
                         "the true nest->feeder vector", median_test=False),
        "a3_dominant": _criterion(per_seed, "a3_dominant", "readout C: the largest "
                                  "component peak is L10's", median_test=False),
        "a4": _criterion(per_seed, "a4", "readout A: unimodal, mode within 15 deg and 15 %",
                         median_test=False),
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
        "a6": _criterion(per_seed, "a6", "every violating encounter lowers r "
                         "(Rule B's 1/(k+1) is a unit test)", share=1.0, median_test=False),
        "training": report("all 10 landmarks met in training (share of seeds), training runs "
                           "needed (median, max)", {"share": float(np.mean(seen)),
                                                    "median": float(np.median(
                                                        [m["n_train"] for m in per_seed])),
                                                    "max": int(max(m["n_train"]
                                                                   for m in per_seed))},
                           None),
    }
