"""Experiment (a): why a seed fails a criterion, from its record and its test leg's events.

The reliability r of a landmark moves only at its encounters (eq. 12: lowered when met more
than d_thr from its stored position, raised by η when met within it) and when it is missing
where expected (lowered). So an unstable landmark left at r >= 0.3 is explained by what the
test runs did to it, in this order of precedence:

* **never met nor checked in the test runs**: no encounter and no missing check in any test
  run (the route no longer passes its expected place); r is what the training left;
* **confirmed several times in one run**: one test run raised r at two or more meetings
  (each meeting confirms it against the position stored at the first meeting of that run);
* **confirmed at the position stored earlier in the same run**: a test run's first meeting
  was displaced (it stores the new position) and a later meeting of that run raised r;
* **re-placed within d_thr of its stored position**: a test run's first meeting raised r
  (the new position happened to lie within d_thr of the stored one);
* **met but never compared (no stored sequence holds it)**: its expected position comes from
  the stored sequences (eq. 12's d is undefined without one), e.g. it was first met in a run
  that stored no sequence at its goal (:func:`unstored_runs`) and no later run stored it:
  r stays 1;
* **first met in the test phase**: a landmark new in a test run starts at r = 1;
* **too few violations**: r fell at every displaced meeting, but it was met displaced too
  rarely (or by too little) to fall below the threshold.

Only test runs (episodes >= ``n_train``) count: training never moves a landmark. The test
leg is the last of the seed's traces.
"""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path
from typing import Any

from neurosim.trace import Trace

from ...contextual import ContextualParams
from ..causes import cause, join
from .acceptance import ANGLE_TOL_DEG, DIST_TOL, _r, readout_value, seed_passes
from .metrics import _contextual_params
from .protocol import STABLE

NOT_TESTED = "never met nor checked in the test runs"
SEVERAL = "confirmed several times in one run"
SAME_RUN = "confirmed at the position stored earlier in the same run"
REPLACED = "re-placed within d_thr of its stored position"
FIRST_IN_TEST = "first met in the test phase"
TOO_FEW = "too few violations"
UNCOMPARED = "met but never compared (no stored sequence holds it)"
L10_DISPLACED = "L10 met away from its stored position"
L10_MISSING = "L10 missing where expected"
TIE = "an unstable landmark ties with L10 at r = 1"
ABOVE = "an unstable landmark above L10"
NO_L10 = "L10 has no component in readout C"
PEAK_TIE = "an unstable landmark's peak ties with L10's"
PEAK_ABOVE = "an unstable landmark's peak above L10's"
MODE_OFF = "mode off the true vector with L10 dominant"
OTHER_DOMINANT = "an unstable landmark's component dominates"
MULTIMODAL = "readout A multimodal"
A_MODE_OFF = "readout A mode off the true vector"
SKEW = "readout A's skewness not below C's"
NO_DROP = "a violating encounter left r unchanged"


#: criteria of seed_passes without causes (none)
LEFT_OUT: tuple[str, ...] = ()


def trace_paths(record: dict[str, Any], expdir: str | Path) -> list[Path]:
    """Return the seed's leg traces, found under ``expdir/traces`` if they were moved there."""
    out = []
    for p in record.get("traces", []):
        moved = Path(expdir) / "traces" / Path(p).name
        out.append(moved if moved.exists() else Path(p))
    return out


def _test_events(test_leg: Path, n_train: int) -> tuple[list[dict[str, Any]], float]:
    """Return the encounter and missing events of the test runs, and the memory's d_thr."""
    with Trace(test_leg) as t:
        d_thr = ContextualParams.model_validate(_contextual_params(t)).memory.d_thr
        ev = [e for e in t.events() if e["kind"] in ("encounter", "missing")
              and e["episode"] >= n_train]
    return ev, float(d_thr)


def unstored_runs(legs: list[Path]) -> frozenset[int]:
    """Return the runs (1-based) that reached the feeder but stored no sequence after it.

    A landmark met only in such runs has no expected position (no sequence holds it).
    """
    out = set()
    for leg in legs:
        with Trace(leg) as t:
            ev = t.events()
        goals = {e["episode"]: e["tick"] for e in ev if e["kind"] == "goal"}
        stored = {e["episode"] for e in ev if e["kind"] == "sequence"
                  and e["tick"] >= goals.get(e["episode"], math.inf)}
        out |= {ep + 1 for ep in goals if ep not in stored}
    return frozenset(out)


def without_retracted(events: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Return ``events`` without the missing verdicts a later encounter of the run retracted.

    A landmark seen where memory expects it after being found missing in the same run has
    its decay undone (encounter payload ``retracted``); that encounter then counts from the
    r before the verdict, so the undoing is not taken for a confirmation.
    """
    out: list[dict[str, Any]] = []
    for e in events:
        p = e["payload"]
        if e["kind"] == "encounter" and p.get("retracted"):
            k = next((i for i in range(len(out) - 1, -1, -1) if out[i]["kind"] == "missing"
                      and out[i]["episode"] == e["episode"]
                      and out[i]["payload"].get("label") == p.get("label")), None)
            if k is not None:
                e = {**e, "payload": {**p, "r_before": out.pop(k)["payload"]["r_before"]}}
        out.append(e)
    return out


def _first_run(m: dict[str, Any], label: str) -> int | None:
    """Return the first run (1-based) after which ``label`` had an r (was met), or None."""
    j = m["landmark_ids"].index(label)
    return next((k + 1 for k, row in enumerate(m["r_per_run"]) if row[j] is not None), None)


def landmark_cause(m: dict[str, Any], events: list[dict[str, Any]], d_thr: float,
                   label: str, unstored: frozenset[int] = frozenset()) -> str:
    """Return why landmark ``label`` kept its r through the test runs (see the module notes).

    Parameters
    ----------
    m : dict
        The seed's record (:func:`synthant.paper.landmark_stability.metrics`).
    events : list of dict
        Encounter and missing events of the test runs (episode >= ``n_train``).
    d_thr : float
        The memory's discrepancy threshold (eq. 12's d is a fraction of the arena's diagonal).
    label : str
        The landmark.
    unstored : frozenset of int
        Runs (1-based) that reached the feeder without storing a sequence (:func:`unstored_runs`).
    """
    mine = without_retracted([e for e in events if e["payload"].get("label") == label])
    r = _r(m, label)
    n_test = m["n_test"]
    first = _first_run(m, label)
    if not mine:
        last = next((row["t_ret"] for row in m["readouts"]["C"]["table"]
                     if row["id"] == label and row["t_ret"] is not None), None)
        where = "never met" if first is None else f"last met in run {last:g}"
        return cause(NOT_TESTED, f"{label} ({where}, r = {r:.2f})")
    runs: dict[int, list[dict[str, Any]]] = defaultdict(list)
    for e in mine:
        runs[e["episode"]].append(e)
    raised: dict[int, list[dict[str, Any]]] = {}
    for ep, evs in runs.items():
        up = [e for e in evs if e["kind"] == "encounter" and e["payload"]["d"] is not None
              and e["payload"]["d"] <= d_thr and e["payload"]["r_after"] > e["payload"]["r_before"]]
        if up:
            raised[ep] = up
    if raised:
        ep = max(raised, key=lambda k: (len(raised[k]), sum(
            e["payload"]["r_after"] - e["payload"]["r_before"] for e in raised[k])))
        up, evs = raised[ep], runs[ep]
        r0, r1 = evs[0]["payload"]["r_before"], evs[-1]["payload"]["r_after"]
        run = f"{label}, run {ep + 1}"
        if len(up) >= 2:
            return cause(SEVERAL, f"{run}: {len(up)} confirmations, r {r0:.2f} -> {r1:.2f}, "
                         f"r = {r:.2f} at the end")
        opening = evs[0]  # the run's first meeting
        if opening is up[0]:
            return cause(REPLACED, f"{run}: d = {opening['payload']['d']:.3f}, r {r0:.2f} -> "
                         f"{r1:.2f}, r = {r:.2f} at the end")
        d0 = opening["payload"].get("d")
        at = ("missing" if opening["kind"] == "missing"
              else "new" if d0 is None else f"d = {d0:.3f}")
        return cause(SAME_RUN, f"{run}: first meeting {at}, then confirmed, r {r0:.2f} -> "
                     f"{r1:.2f}, r = {r:.2f} at the end")
    bad = [e for e in mine if e["kind"] == "missing" or (
        e["payload"]["d"] is not None and e["payload"]["d"] > d_thr)]
    ds = [e["payload"]["d"] for e in bad if e["kind"] == "encounter"]
    if not bad and all(e["payload"]["d"] is None for e in mine):
        how = "" if first is None else f", first met in run {first}" + (
            ", which stored no sequence at its goal" if first in unstored else "")
        return cause(UNCOMPARED, f"{label} ({len(mine)} meeting{'' if len(mine) == 1 else 's'}"
                     f" in {len(runs)} test run{'' if len(runs) == 1 else 's'}{how}, "
                     f"r = {r:.2f})")
    largest = f", largest d = {max(ds):.2f}" if ds else ""
    counts = (f"{len(bad)} violating meeting{'' if len(bad) == 1 else 's'} in {len(runs)} of "
              f"{n_test} test runs{largest}")
    if first is not None and first > m["n_train"]:
        return cause(FIRST_IN_TEST, f"{label} (run {first}, r starts at 1, {counts}, "
                     f"r = {r:.2f})")
    return cause(TOO_FEW, f"{label} ({counts}, r = {r:.2f})")


def _l10(m: dict[str, Any], events: list[dict[str, Any]], d_thr: float) -> str:
    """Why L10 ended below 0.8: its missing checks and displaced meetings."""
    mine = without_retracted([e for e in events if e["payload"].get("label") == STABLE])
    miss = [e for e in mine if e["kind"] == "missing"]
    far = [e for e in mine if e["kind"] == "encounter" and e["payload"]["d"] is not None
           and e["payload"]["d"] > d_thr]
    j = m["landmark_ids"].index(STABLE)
    row = m["r_per_run"][m["n_train"] - 1]
    trained = row[j] if row[j] is not None else 1.0
    r = _r(m, STABLE)
    parts = []
    if far:
        ds = ", ".join(f"run {e['episode'] + 1} d = {e['payload']['d']:.2f}" for e in far[:4])
        parts.append(cause(L10_DISPLACED, f"{len(far)} meetings ({ds}), r {trained:.2f} "
                           f"after training -> {r:.2f}"))
    if miss:
        runs = sorted({e["episode"] + 1 for e in miss})
        parts.append(cause(L10_MISSING, f"{len(miss)} times (runs {runs}), r {trained:.2f} "
                           f"after training -> {r:.2f}"))
    if not parts:  # lowered in the training already
        parts.append(cause(L10_DISPLACED, f"in the training: r = {trained:.2f} after run "
                           f"{m['n_train']}"))
    return join(parts)


def _unstable_causes(m: dict[str, Any], events: list[dict[str, Any]], d_thr: float,
                     above: float, unstored: frozenset[int]) -> str:
    names = [n for n in m["landmark_ids"] if n != STABLE and _r(m, n) >= above]
    names.sort(key=lambda n: -_r(m, n))
    return join(landmark_cause(m, events, d_thr, n, unstored) for n in names)


def _component(m: dict[str, Any], name: str) -> dict[str, Any] | None:
    row = next((r for r in m["readouts"]["C"]["table"] if r["id"] == name), None)
    return row if row is not None and row.get("peak") is not None else None


def _describe(row: dict[str, Any]) -> str:
    return f"{row['id']} (r = {row['r']:.2f}, t_ret = {row['t_ret']:g}, peak {row['peak']:.3f})"


def _errors(m: dict[str, Any], k: str) -> str:
    a, d = readout_value(m, k, "angle_error_deg"), readout_value(m, k, "distance_error")
    return (f"angle error {a:.0f} deg (tolerance {ANGLE_TOL_DEG:g}), distance error "
            f"{100 * d:.0f} % (tolerance {100 * DIST_TOL:g})")


def _dominance(m: dict[str, Any], unstored: frozenset[int]) -> str:
    """Why L10's component is not the largest of readout C."""
    own = _component(m, STABLE)
    if own is None:
        t_ret = next(r["t_ret"] for r in m["readouts"]["C"]["table"] if r["id"] == STABLE)
        first = _first_run(m, STABLE)
        seen = "never met" if first is None else f"first met in run {first}" + (
            ", which stored no sequence at its goal" if first in unstored else "") + (
            f", last met in run {t_ret:g}" if t_ret is not None else "")
        return cause(NO_L10, f"no goal vector through L10 ({seen}), dominant "
                     f"{m['readouts']['C'].get('dominant')}")
    dom = _component(m, m["readouts"]["C"].get("dominant"))
    if dom is None or dom["id"] == STABLE:
        return ""
    kind = PEAK_TIE if math.isclose(dom["peak"], own["peak"], rel_tol=1e-9) else PEAK_ABOVE
    return cause(kind, f"{_describe(dom)} against L10 {_describe(own)[4:]}")


def causes(record: dict[str, Any], traces: list[Path]) -> dict[str, str]:
    """Return ``{criterion: cause}`` for every criterion seed ``record`` fails.

    Parameters
    ----------
    record : dict
        The seed's record (:func:`synthant.paper.landmark_stability.run_seed`).
    traces : list of Path
        The seed's leg traces in run order (:func:`trace_paths`); the last is the test leg.
    """
    if all(seed_passes(record).values()):
        return {}
    events, d_thr = _test_events(traces[-1], record["n_train"])
    return explain(record, events, d_thr, unstored_runs(traces))


def explain(m: dict[str, Any], events: list[dict[str, Any]], d_thr: float,
            unstored: frozenset[int] = frozenset()) -> dict[str, str]:
    """Return ``{criterion: cause}`` of :func:`causes` from what it read of the traces.

    Parameters
    ----------
    m : dict
        The seed's record.
    events : list of dict
        Encounter and missing events of the test runs (episode >= ``n_train``).
    d_thr : float
        The memory's discrepancy threshold.
    unstored : frozenset of int
        Runs that reached the feeder without storing a sequence (:func:`unstored_runs`).
    """
    failed = [n for n, ok in seed_passes(m).items() if not ok]
    out: dict[str, str] = {}
    for name in failed:
        if name == "a1":
            out[name] = _l10(m, events, d_thr)
        elif name == "a1_top":
            r10 = _r(m, STABLE)
            rivals = [n for n in m["landmark_ids"] if n != STABLE and _r(m, n) >= r10]
            parts = [cause(TIE if _r(m, n) == r10 == 1.0 else ABOVE,
                           f"{n} at r = {_r(m, n):.2f}, L10 at {r10:.2f} ("
                           f"{landmark_cause(m, events, d_thr, n, unstored)})") for n in rivals]
            out[name] = join(parts)
        elif name == "a2":
            out[name] = _unstable_causes(m, events, d_thr, 0.3, unstored)
        elif name == "a2_median":
            out[name] = _unstable_causes(m, events, d_thr, 0.15, unstored)
        elif name == "a2_ratio":
            out[name] = (_l10(m, events, d_thr) if _r(m, STABLE) < 0.8
                         else _unstable_causes(m, events, d_thr, 0.15, unstored))
        elif name == "a3":
            dom = _component(m, m["readouts"]["C"].get("dominant"))
            if _component(m, STABLE) is None:
                out[name] = f"{_dominance(m, unstored)}, {_errors(m, 'C')}"
            elif dom is not None and dom["id"] != STABLE:
                out[name] = cause(OTHER_DOMINANT, f"{_describe(dom)}, {_errors(m, 'C')}")
            else:
                out[name] = cause(MODE_OFF, _errors(m, "C"))
        elif name == "a3_dominant":
            out[name] = _dominance(m, unstored)
        elif name == "a4":
            a = m["readouts"]["A"]
            out[name] = (cause(MULTIMODAL, f"{a.get('modes')} modes, {_errors(m, 'A')}")
                         if a.get("modes") != 1 else cause(A_MODE_OFF, _errors(m, "A")))
        elif name == "a5":
            sa, sc = readout_value(m, "A", "skew_peaks"), readout_value(m, "C", "skew_peaks")
            out[name] = cause(SKEW, f"A {sa:.2f}, C {sc:.2f}")
        elif name == "a6":
            share = m["violation_drops"]
            out[name] = cause(NO_DROP, "no violation" if share is None else
                              f"{100 * (1 - share):.0f} % of the violating encounters")
    return out

