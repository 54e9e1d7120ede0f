"""Experiment (c): why a seed fails a criterion, from its record and its trace.

The classes, by criterion (R the removal run 22, S the restoration run 23):

* c1, c6t_rise (and c2 when TRT(R) is short): how run R's search went: no missing landmark
  detected (the middle pair bypassed), no search, or the search ended (at the feeder's
  odour, confident, by timeout) after so many seconds, from so far from the feeder, having
  met which landmarks. c1 also: a slow baseline run inflating the baseline.
* c2, c4, c6t_fall, c7: what a run spent its extra time on, against the run it is compared
  with: the behaviour (the contextual module's recorded ``mode``: avoidance, vector or memory
  guidance, a search, ...) with the largest excess in seconds.
* c3, c6t_restored: run S's low-confidence search (none, or how soon it ended), or c3's
  baseline SD inflated by one slow baseline run.
* c5 and its parts: run R's search anchors (too few: the search ended before going home;
  not monotone: which anchor moved away from the nest) or its closest approach to the nest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from neurosim.trace import Trace

from ..causes import cause
from .acceptance import NEAR_NEST_SHARE, _z, at_run, ratio, seed_passes
from .metrics import ARENA, BASELINE_RUNS

NO_MISSING = "no missing landmark detected in run {R} (the middle pair bypassed)"
NO_SEARCH = "no search in run {R}"
SEARCH_END = {"odour": "run {R} search ended at the feeder's odour",
              "confident": "run {R} search regained confidence",
              "timeout": "run {R} search timed out",
              "episode_end": "run {R} ended during its search",
              None: "run {R} search never ended"}
BASE_SLOW = "baseline inflated by a slow baseline run"
BASE_SD = "baseline SD inflated by a slow baseline run"
NO_LC = "no low-confidence search in run {S}"
LC_QUICK = "run {S} low-confidence search ended soon"
EARLY_END = "run {R} search ended before going home"
NOT_MONOTONE = "run {R} anchors not monotone"
NOT_NEAR = "run {R} search did not come within {share:g} D of the nest"
EXCESS = "run {run} {verb} by {what}"
#: criteria without causes: the original c6 fractions (§4.3), replaced by c6t (§10.3)
LEFT_OUT = ("c6_rise", "c6_restored", "c6_fall")
#: the behaviours of the contextual module's ``mode`` record, as the classes name them
BEHAVIOUR_WORDS = {"explore": "exploring", "vector": "vector guidance",
                   "memory": "memory guidance", "search": "a search",
                   "feeder_approach": "the feeder approach", "avoid": "avoidance"}


def trace_paths(record: dict[str, Any], expdir: str | Path) -> list[Path]:
    """Return the seed's trace, found under ``expdir/traces`` if it was moved there."""
    moved = Path(expdir) / "traces" / Path(record["trace"]).name
    return [moved if moved.exists() else Path(record["trace"])]


@dataclass
class Runs:
    """One trace read for the causes: per-run events and seconds per behaviour.

    Attributes
    ----------
    events : dict
        Episode index -> that run's events, in tick order.
    seconds : dict
        Episode index -> behaviour label -> seconds (recorded ticks x dt).
    feeder : (float, float)
        The feeder in the path-integration frame (nest at the origin).
    """

    events: dict[int, list[dict[str, Any]]]
    seconds: dict[int, dict[str, float]]
    feeder: tuple[float, float]

    @classmethod
    def read(cls, path: Path) -> Runs:
        """Read ``path`` (a trace of the experiment)."""
        with Trace(path) as t:
            ev = sorted(t.events(), key=lambda e: e["tick"])
            episodes = t.episodes
            ticks = t.ticks
            mode = t.module("contextual", "mode").ravel()
            labels = list(t.dataset_attrs("modules/contextual")["mode_labels"])
            arena = t.dataset_attrs(f"modules/{ARENA}")
            dt = t.dt * float(t.attrs.get("record_every", 1))
        events: dict[int, list[dict[str, Any]]] = {}
        for e in ev:
            events.setdefault(int(e["episode"]), []).append(e)
        seconds = {}
        for e in episodes:
            sel = (ticks >= e["start_tick"]) & (ticks <= e["end_tick"])
            codes = np.bincount(mode[sel].astype(int), minlength=len(labels))
            seconds[int(e["index"])] = {lab: float(n) * dt for lab, n in zip(
                labels, codes, strict=False)}
        feeder = (float(arena["feeder"][0]) - float(arena["nest"][0]),
                  float(arena["feeder"][1]) - float(arena["nest"][1]))
        return cls(events, seconds, feeder)

    def run(self, run: int) -> list[dict[str, Any]]:
        """Return the events of 1-based ``run``."""
        return self.events.get(run - 1, [])


def _search(runs: Runs, run: int, start_tick: int) -> tuple[list[dict[str, Any]], str]:
    """Return the events of the search of ``run`` that started at ``start_tick``, described."""
    ev = [e for e in runs.run(run) if e["tick"] >= start_tick]
    first = next((i for i, e in enumerate(ev) if e["kind"] == "search"
                  and e["payload"].get("phase") == "start"), 0)
    ev = ev[first:]
    end = next((i for i, e in enumerate(ev) if e["kind"] == "search"
                and e["payload"].get("phase") == "end"), len(ev) - 1)
    ev = ev[:end + 1]
    start = ev[0]["payload"] if ev else {}
    last = ev[-1]["payload"] if ev and ev[-1]["kind"] == "search" else {}
    meetings = [e["payload"]["label"] for e in ev if e["kind"] == "encounter"]
    met = list(dict.fromkeys(meetings))
    anchors = sum(1 for e in ev if e["kind"] == "search_anchor")
    text = [f"after {last['duration']:.1f} s at con {last['con']:.2f}" if "duration" in last
            else "open at the run's end"]
    if "x" in start:
        far = math.hypot(start["x"] - runs.feeder[0], start["y"] - runs.feeder[1])
        text.append(f"started {far:.2f} m from the feeder")
    text.append(f"{anchors} anchor{'' if anchors == 1 else 's'}")
    text.append(f"met {' '.join(met)} ({len(meetings)} meetings)" if len(meetings) > 1
                else f"met {met[0]}" if met else "met no landmark")
    return ev, ", ".join(text)


def removal_search(rec: dict[str, Any], runs: Runs, extra: str = "") -> str:
    """Return how run R's (first) search went, as a cause (see the module notes).

    ``extra`` is appended to the specifics.
    """
    R = rec["remove_run"]
    trt = at_run(rec, "trt", R)
    if not rec["searches"]:
        missing = [e for e in runs.run(R) if e["kind"] == "missing"]
        if not missing:
            return cause(NO_MISSING.format(R=R), f"TRT {trt:.1f} s{extra}")
        return cause(NO_SEARCH.format(R=R), f"{len(missing)} missing, TRT {trt:.1f} s{extra}")
    s = rec["searches"][0]
    _, text = _search(runs, R, s["start_tick"])
    more = f", {len(rec['searches'])} searches" if len(rec["searches"]) > 1 else ""
    return cause(SEARCH_END.get(s["end"], SEARCH_END[None]).format(R=R),
                 f"{text}{more}, TRT {trt:.1f} s against baseline {rec['baseline']:.1f} s"
                 f"{extra}")


def _largest_excess(runs: Runs, run: int, ref: list[int]) -> tuple[str, float, float] | None:
    """Return the behaviour with the most extra seconds in ``run`` against runs ``ref``.

    Returns its label, its seconds in ``run`` and its median seconds in ``ref``; None if
    ``run`` has no recorded ticks.
    """
    mine = runs.seconds.get(run - 1, {})
    if not mine:
        return None
    base = {k: float(np.median([runs.seconds.get(r - 1, {}).get(k, 0.0) for r in ref]))
            for k in mine}
    what = max(mine, key=lambda k: mine[k] - base[k])
    return what, mine[what], base[what]


def excess(rec: dict[str, Any], runs: Runs, run: int, ref: list[int],
           verb: str = "slowed", extra: str = "") -> str:
    """Return the behaviour ``run`` spent most extra seconds on against runs ``ref``.

    ``extra`` is appended to the specifics.
    """
    found = _largest_excess(runs, run, ref)
    if found is None:
        return cause(EXCESS.format(run=run, verb=verb, what="nothing recorded"), extra[2:])
    what, mine, base = found
    refs = f"run {ref[0]}" if len(ref) == 1 else f"runs {ref[0]}-{ref[-1]} (median)"
    return cause(EXCESS.format(run=run, verb=verb, what=BEHAVIOUR_WORDS.get(what, what)),
                 f"{mine:.1f} s against {base:.1f} s in {refs}, TRT "
                 f"{at_run(rec, 'trt', run):.1f} s against "
                 f"{np.median([at_run(rec, 'trt', r) for r in ref]):.1f} s{extra}")


def _baseline_runs(rec: dict[str, Any]) -> list[int]:
    R = rec["remove_run"]
    return list(range(max(2, R - BASELINE_RUNS), R))


def _slowest_baseline(rec: dict[str, Any], runs: Runs) -> tuple[int, str]:
    """Return the slowest baseline run and its specifics (TRT, what it spent it on)."""
    base = _baseline_runs(rec)
    trt = [at_run(rec, "trt", k) for k in base]
    k = base[int(np.nanargmax(trt))]
    found = _largest_excess(runs, k, [j for j in base if j != k])
    spent = "" if found is None else (
        f" ({found[1]:.1f} s of {BEHAVIOUR_WORDS.get(found[0], found[0])} against "
        f"{found[2]:.1f} s)")
    return k, (f"run {k} took {max(trt):.1f} s against a median {np.nanmedian(trt):.1f} s"
               f"{spent}")


def _restoration_search(rec: dict[str, Any], runs: Runs, extra: str) -> str:
    S = rec["restore_run"]
    lc = [e for e in runs.run(S) if e["kind"] == "search"
          and e["payload"].get("phase") == "start" and e["payload"].get("cause")
          == "low_confidence"]
    if not lc:
        return cause(NO_LC.format(S=S), extra)
    _, text = _search(runs, S, lc[0]["tick"])
    return cause(LC_QUICK.format(S=S), f"{text}, {extra}")


def _anchors(rec: dict[str, Any], runs: Runs) -> str:
    R = rec["remove_run"]
    if not rec["searches"]:
        return removal_search(rec, runs)
    best = max(rec["searches"], key=lambda s: len(s["anchors"]))
    dist = [math.hypot(a[0], a[1]) for a in best["anchors"]]
    if len(dist) < 2:
        _, text = _search(runs, R, best["start_tick"])
        return cause(EARLY_END.format(R=R), f"ended by {best['end']} {text}")
    k = next((i for i in range(1, len(dist)) if dist[i] > dist[i - 1] + 1e-9), None)
    if k is None:  # monotone up to a reset that anchors_monotone stops at: too few before it
        return cause(EARLY_END.format(R=R), f"{len(dist)} anchors, the first reset too soon")
    return cause(NOT_MONOTONE.format(R=R), f"anchor {k + 1} ({best['anchors'][k][2]}) moved "
                 f"from {dist[k - 1]:.2f} to {dist[k]:.2f} m from the nest, search ended by "
                 f"{best['end']}")


def _closest(rec: dict[str, Any], runs: Runs) -> str:
    R = rec["remove_run"]
    if not rec["searches"]:
        return removal_search(rec, runs)
    c = rec["closest_nest"]
    share = ratio(c if c is not None else math.nan, rec["nest_feeder"])
    return cause(NOT_NEAR.format(R=R, share=NEAR_NEST_SHARE),
                 f"closest {share:.2f} D, first search ended by {rec['searches'][0]['end']}")


def causes(record: dict[str, Any], traces: list[Path]) -> dict[str, str]:
    """Return ``{criterion: cause}`` for every criterion seed ``record`` fails.

    The criteria of :data:`LEFT_OUT` are not explained.

    Parameters
    ----------
    record : dict
        The seed's record (:func:`synthant.paper.manipulation.run_seed`).
    traces : list of Path
        ``[the seed's trace]`` (:func:`trace_paths`).
    """
    if all(ok or n in LEFT_OUT for n, ok in seed_passes(record).items()):
        return {}
    return explain(record, Runs.read(traces[0]))


def explain(rec: dict[str, Any], runs: Runs) -> dict[str, str]:
    """Return ``{criterion: cause}`` of :func:`causes` from the trace read as ``runs``."""
    failed = [n for n, ok in seed_passes(rec).items() if not ok and n not in LEFT_OUT]
    R, S, last = rec["remove_run"], rec["restore_run"], rec["runs"]
    c1_fails = "c1" in failed
    out: dict[str, str] = {}
    for name in failed:
        if name == "c1":
            med = float(np.nanmedian([at_run(rec, "trt", k) for k in _baseline_runs(rec)]))
            if at_run(rec, "trt", R) >= 2.0 * med:
                out[name] = cause(BASE_SLOW, f"{_slowest_baseline(rec, runs)[1]}, TRT({R}) "
                                  f"{at_run(rec, 'trt', R):.1f} s")
            else:
                out[name] = removal_search(rec, runs)
        elif name == "c2":
            out[name] = removal_search(rec, runs) if c1_fails else excess(rec, runs, S, [R])
        elif name == "c3":
            k, slow = _slowest_baseline(rec, runs)
            rest = [at_run(rec, "trt", j) for j in _baseline_runs(rec) if j != k]
            sd = float(np.std(rest, ddof=1)) if len(rest) > 1 else math.nan
            z_without = ratio(at_run(rec, "trt", S) - float(np.mean(rest)), sd)
            extra = (f"TRT({S}) {at_run(rec, 'trt', S):.1f} s against baseline "
                     f"{rec['baseline']:.1f} ± {rec['baseline_sd'] or 0.0:.1f} s, z = "
                     f"{_z(rec):.2f}")
            out[name] = (cause(BASE_SD, f"{slow}, {extra}, {z_without:.1f} without run {k}")
                         if math.isfinite(z_without) and z_without > 2.0
                         else _restoration_search(rec, runs, extra))
        elif name == "c4":
            out[name] = excess(rec, runs, last, [S])
        elif name in ("c5", "c5_anchors"):
            out[name] = (_closest(rec, runs) if name == "c5" and rec["anchors_monotone"]
                         else _anchors(rec, runs))
        elif name == "c5_closest":
            out[name] = _closest(rec, runs)
        elif name == "c6t_rise":
            out[name] = removal_search(rec, runs, f", ROI {at_run(rec, 't_roi', R):.1f} s "
                                       f"against {at_run(rec, 't_roi', R - 1):.1f} s in run "
                                       f"{R - 1}")
        elif name == "c6t_restored":
            out[name] = _restoration_search(rec, runs, f"ROI {at_run(rec, 't_roi', S):.1f} s "
                                            f"against {at_run(rec, 't_roi', R - 1):.1f} s in "
                                            f"run {R - 1}")
        elif name == "c6t_fall":
            out[name] = excess(rec, runs, last, [S], extra=f", ROI "
                               f"{at_run(rec, 't_roi', last):.1f} s against "
                               f"{at_run(rec, 't_roi', S):.1f} s in run {S}")
        elif name == "c7":
            out[name] = excess(rec, runs, R - 1, _baseline_runs(rec)[:-1], verb="detoured")
    return out
