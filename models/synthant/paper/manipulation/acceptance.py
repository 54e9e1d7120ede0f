"""Experiment (c) acceptance criteria c1-c7 (model.md §4.3, §10.3) over the per-seed metrics."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ..stats import criterion, finite_or_none, passes, report
from .metrics import ROI_RADIUS

NEAR_NEST_SHARE = 0.4  # c5: within 0.4 x nest-feeder distance
STRAIGHTNESS_MIN = 0.75  # c7


def at_run(rec: dict, key: str, run: int) -> float:
    """Return ``rec[key]`` of 1-based ``run`` as a float, NaN if missing or None."""
    v = rec[key]
    if run < 1 or run > len(v) or v[run - 1] is None:
        return math.nan
    return float(v[run - 1])


def ratio(a: float, b: float) -> float:
    """Return ``a / b``: NaN if either is not finite, inf (or NaN for 0 / 0) when ``b`` is 0."""
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.nan
    if b == 0:
        return math.inf if a > 0 else math.nan
    return a / b


def _runs(r: dict) -> tuple[int, int, int]:
    """Return the removal run, the restoration run and the last run of a record."""
    return r["remove_run"], r["restore_run"], r["runs"]


def _z(r: dict) -> float:
    sd = r["baseline_sd"]
    base = r["baseline"]
    if sd is None or base is None:
        return math.nan
    t = at_run(r, "trt", _runs(r)[1])
    return ratio(t - base, sd)


def _c5(r: dict) -> float:
    c = r["closest_nest"]
    near = c is not None and c <= NEAR_NEST_SHARE * r["nest_feeder"]
    return float(bool(r["anchors_monotone"]) and near)


def _roi(key: str, num: int, den: int) -> Callable[[dict], float]:
    """ROI value ``key`` of run ``num`` over run ``den``.

    The runs are numbered 0: the one before the removal, 1: the removal, 2: the restoration,
    3: the last run.
    """
    def value(r: dict) -> float:
        R, S, last = _runs(r)
        runs = (R - 1, R, S, last)
        return ratio(at_run(r, key, runs[num]), at_run(r, key, runs[den]))
    return value


#: the per-seed value and test of every criterion a seed passes or fails by itself: name ->
#: (value(record), test(value)); :func:`criteria` and :func:`seed_passes` both use them
#: (c4's median trend is over seeds, so a seed only passes or fails its ratio)
SEED_TESTS: dict[str, tuple[Callable[[dict], float], Callable[[float], bool]]] = {
    "c1": (lambda r: ratio(at_run(r, "trt", _runs(r)[0]), r["baseline"] or math.nan),
           lambda v: v >= 2.0),
    "c2": (lambda r: ratio(at_run(r, "trt", _runs(r)[1]), at_run(r, "trt", _runs(r)[0])),
           lambda v: v < 1.0),
    "c3": (_z, lambda v: v > 2.0),
    "c4": (lambda r: ratio(at_run(r, "trt", _runs(r)[2]), at_run(r, "trt", _runs(r)[1])),
           lambda v: v < 1.0),
    "c5": (_c5, lambda v: v >= 0.5),
    "c5_anchors": (lambda r: float(r["anchors_monotone"]), lambda v: v >= 0.5),
    "c5_closest": (lambda r: ratio(r["closest_nest"] if r["closest_nest"] is not None
                                   else math.nan, r["nest_feeder"]),
                   lambda v: v <= NEAR_NEST_SHARE),
    **{f"{tag}_{part}": (_roi(key, num, den), test)
       for key, tag in (("t_roi", "c6t"), ("d_roi", "c6"))
       for part, num, den, test in (("rise", 1, 0, lambda v: v >= 2.0),
                                    ("restored", 2, 0, lambda v: v >= 1.5),
                                    ("fall", 3, 2, lambda v: v < 1.0))},
    "c7": (lambda r: at_run(r, "straightness", _runs(r)[0] - 1),
           lambda v: v >= STRAIGHTNESS_MIN),
}


def seed_passes(r: dict) -> dict[str, bool]:
    """Whether one seed's record passes each criterion of :data:`SEED_TESTS`."""
    return {name: passes(value(r), test) for name, (value, test) in SEED_TESTS.items()}


def criteria(per_seed: Sequence[dict]) -> dict[str, dict]:
    """Evaluate the acceptance criteria c1-c7 of docs/model.md §4.3 with the §10.3 corrections.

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

    def crit(name: str, what: str) -> dict:
        value, test = SEED_TESTS[name]
        return criterion([value(r) for r in recs], test, what)

    out: dict[str, dict] = {}
    out["c1"] = crit("c1", f"TRT({R}) / baseline >= 2 (rise at manipulation)")
    out["c2"] = crit("c2", f"TRT({S}) / TRT({R}) < 1 (fall at restoration)")
    out["c3"] = crit("c3", f"(TRT({S}) - baseline) / SD(baseline runs) > 2 (not yet recovered)")
    c4 = crit("c4", f"TRT({last}) / TRT({S}) < 1, and the median normalised "
              f"TRT is non-increasing over runs {S}..{last}")
    med = [float(np.nanmedian([at_run(r, "norm_trt", k) for r in recs]))
           for k in range(S, last + 1)]
    trend = all(b <= a for a, b in zip(med, med[1:], strict=False))
    c4.update(median_trend=med, trend_monotone=bool(trend), holds=bool(c4["holds"] and trend))
    out["c4"] = c4
    out["c5"] = crit("c5", f"run {R}: search anchors move monotonically towards the nest and "
                     f"the robot comes within {NEAR_NEST_SHARE} D of the nest")
    out["c5_anchors"] = crit("c5_anchors", f"run {R}: some search has >= 2 anchors "
                             "approaching the nest monotonically (part of c5)")
    out["c5_closest"] = crit("c5_closest", f"run {R}: closest approach to the nest after the "
                             f"search started / D <= {NEAR_NEST_SHARE} (part of c5)")
    for tag, unit in (("c6t", "seconds"), ("c6", "fraction of the run")):
        out[f"{tag}_rise"] = crit(f"{tag}_rise", f"ROI {unit} within {ROI_RADIUS} m of the "
                                  f"middle pair: run {R} / run {k21} >= 2")
        out[f"{tag}_restored"] = crit(f"{tag}_restored", f"ROI {unit}: run {S} / run {k21} "
                                      ">= 1.5 (low-intensity search)")
        out[f"{tag}_fall"] = crit(f"{tag}_fall", f"ROI {unit}: run {last} / run {S} < 1")
    out["c6t"] = report("c6t_rise and c6t_restored and c6t_fall (§10.3, seconds in the ROI)",
                        None, all(out[f"c6t_{s}"]["holds"] for s in ("rise", "restored", "fall")))
    out["c6"] = report("c6_rise and c6_restored and c6_fall (§4.3 original, fractions)",
                       None, all(out[f"c6_{s}"]["holds"] for s in ("rise", "restored", "fall")))
    out["c7"] = crit("c7", f"run {k21} straightness D / path length >= {STRAIGHTNESS_MIN}")
    out["baseline"] = report("baseline TRT (s): median over seeds of mean(TRT) of the runs "
                             "before the manipulation, and median CV",
                             finite_or_none(np.nanmedian([r["baseline"] if r["baseline"] is not None
                                                else math.nan for r in recs])), None,
                             cv=finite_or_none(np.nanmedian([ratio(r["baseline_sd"] or math.nan,
                                                          r["baseline"] or math.nan)
                                                   for r in recs])))
    return out
