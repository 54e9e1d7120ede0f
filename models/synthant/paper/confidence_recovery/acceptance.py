"""Experiment (b) acceptance criteria b1 and b2 (model.md §4.2, §10.3) over the per-seed results."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..stats import criterion, passes, report
from .protocol import CASES, READINGS, THETAS, condition_key

#: b1's per-seed test of T_ε (in one θ condition the seed searched in)
_B1_TEST = math.isfinite


def seed_t_eps(s: dict[str, Any], key: str) -> float:
    """T_ε of one seed in one condition: s, ``inf`` never, NaN without a search."""
    c = s["conditions"].get(key)
    if c is None or not c["searched"]:
        return math.nan
    return math.inf if c["t_eps"] is None else float(c["t_eps"])


def t_eps_values(per_seed: list[dict[str, Any]], key: str) -> np.ndarray:
    """T_ε per seed for one condition: s, ``inf`` never, NaN without a search."""
    return np.array([seed_t_eps(s, key) for s in per_seed], dtype=float)


def seed_passes(s: dict[str, Any]) -> dict[str, bool | None]:
    """Whether one seed passes b1's per-seed part in each case × reading of θ.

    The part of b1 a seed passes or fails is T_ε finite in every θ it searched; the rise of
    the median con(t) is over seeds. ``None``: the seed searched in no θ of that case and
    reading (b1's share leaves it out).
    """
    out: dict[str, bool | None] = {}
    for case in CASES:
        for reading in READINGS:
            t = [seed_t_eps(s, condition_key(case, reading, th)) for th in THETAS]
            searched = [x for x in t if not math.isnan(x)]
            out[f"b1[{case}/{reading}]"] = (all(passes(x, _B1_TEST) for x in searched)
                                            if searched else None)
    return out


def curves(per_seed: list[dict[str, Any]], key: str) -> np.ndarray:
    """con(t) curves of one condition, seeds × samples (seeds without a search left out)."""
    rows = [s["conditions"][key]["curve"] for s in per_seed
            if key in s["conditions"] and s["conditions"][key]["searched"]]
    if not rows:  # no seed searched: an empty (0, 0) array, not a failing reshape
        return np.zeros((0, 0))
    return np.array(rows, dtype=float).reshape(len(rows), -1)


def nan_median(x: np.ndarray) -> float:
    """Return the median of the non-NaN values (inf counts), NaN if there are none."""
    x = x[~np.isnan(x)]
    return float(np.median(x)) if x.size else math.nan


def _json(x: float) -> float | str | None:
    return None if math.isnan(x) else ("inf" if math.isinf(x) else float(x))


def mann_whitney_less(a: ArrayLike, b: ArrayLike) -> float:
    """One-sided Mann-Whitney p for "a tends to be smaller than b" (NaN dropped, ∞ ranks last).

    ∞ (never) is replaced by a value above every finite one: ranks are all the test uses.
    """
    from scipy.stats import mannwhitneyu

    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    x, y = x[~np.isnan(x)], y[~np.isnan(y)]
    if x.size == 0 or y.size == 0:
        return math.nan
    fin = np.concatenate([x, y])
    big = (np.max(fin[np.isfinite(fin)]) + 1.0) * 10.0 if np.isfinite(fin).any() else 1.0
    x, y = np.where(np.isinf(x), big, x), np.where(np.isinf(y), big, y)
    return float(mannwhitneyu(x, y, alternative="less").pvalue)


def _b1(per_seed: list[dict[str, Any]], case: str, reading: str) -> dict[str, Any]:
    per_theta, holds = {}, True
    for th in THETAS:
        key = condition_key(case, reading, th)
        t = t_eps_values(per_seed, key)
        searched = t[~np.isnan(t)]
        share = criterion(searched, _B1_TEST, "T_eps finite", share=0.9, median_test=False)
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


def _b2(per_seed: list[dict[str, Any]], case: str, reading: str) -> dict[str, Any]:
    t = {th: t_eps_values(per_seed, condition_key(case, reading, th)) for th in THETAS}
    med = {th: nan_median(v) for th, v in t.items()}
    t1, t2, t3 = THETAS
    ordered = bool(med[t3] < med[t2] < med[t1])
    p = mann_whitney_less(t[t3], t[t1])
    holds = ordered and math.isfinite(p) and p < 0.05
    return report(f"b2 [{case}, {reading}] (reported, not required): median T_eps(16) < "
                  "T_eps(8) < T_eps(4) and one-sided Mann-Whitney T_eps(16) < T_eps(4), p < 0.05",
                  {f"{th:g}": _json(m) for th, m in med.items()}, bool(holds),
                  ordered=ordered, p_mann_whitney=None if math.isnan(p) else p, required=False)


def criteria(per_seed: list[dict[str, Any]]) -> dict[str, Any]:
    """b1 and b2 (docs/model.md §4.2, §10.3) for every case × reading of θ.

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
