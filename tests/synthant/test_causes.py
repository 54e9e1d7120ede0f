"""Causes of failing seeds: every class of the three experiments on small synthetic records."""

from __future__ import annotations

import copy
import importlib.util
import json

import pytest
from synthant.paper import causes as ct
from synthant.paper.confidence_recovery import causes as cb
from synthant.paper.confidence_recovery.protocol import FULL, THETAS, condition_key
from synthant.paper.landmark_stability import causes as ca
from synthant.paper.manipulation import causes as cc
from synthant.paper.manipulation.metrics import baseline_stats, normalised

# ----------------------------------------------------------------------------- shared table


def test_cause_texts_give_back_their_classes_and_the_table_counts_seeds_per_class():
    text = ct.join([ct.cause("class A", "L1: run 3"), ct.cause("class B", "x"),
                    ct.cause("class A", "L1: run 3")])
    assert text == "class A: L1: run 3; class B: x"
    assert ct.kinds(text) == ["class A", "class B"]
    t = ct.table({1: {"c1": text}, 2: {"c1": "class A: L2"}, 3: {}}, order=["c0", "c1"])
    assert list(t) == ["c0", "c1"]
    assert t["c0"] == {"seeds": [], "counts": {}, "causes": {}}
    assert t["c1"]["seeds"] == [1, 2]
    assert t["c1"]["counts"] == {"class A": 2, "class B": 1}
    assert t["c1"]["causes"]["2"] == "class A: L2"


# ----------------------------------------------------------------------------- (a)

IDS = [f"L{i}" for i in range(1, 11)]
D_THR = 0.06


def _readout(dominant="L10", peaks=None, modes=1, err=(1.0, 0.02), skew=2.0):
    peaks = peaks or {n: (0.4 if n == "L10" else 0.01) for n in IDS}
    table = [{"id": n, "r": 1.0 if n == "L10" else 0.0, "t_ret": 20.0, "peak": peaks.get(n)}
             for n in IDS]
    return {"dominant": dominant, "modes": modes, "angle_error_deg": err[0],
            "distance_error": err[1], "skew_peaks": skew, "table": table}


def _a_record(r_final=None, first_met=None):
    """A passing seed of 10 training and 10 test runs; ``first_met``: label -> first run."""
    r = {n: 0.0 for n in IDS} | {"L10": 1.0} | (r_final or {})
    first = {n: 1 for n in IDS} | (first_met or {})
    per_run = [[r[n] if k + 1 >= first[n] else None for n in IDS] for k in range(20)]
    return {"seed": 1, "n_train": 10, "n_test": 10, "landmark_ids": IDS, "r_final": r,
            "r_per_run": per_run, "violation_drops": 1.0, "outcomes": ["goal"] * 20,
            "readouts": {"A": _readout(skew=-1.0), "B": _readout(), "C": _readout(skew=2.5)}}


def _enc(run, label, d, r0, r1, new=False):
    return {"tick": run * 1000, "episode": run - 1, "kind": "encounter",
            "payload": {"label": label, "d": d, "r_before": r0, "r_after": r1, "new": new}}


def _miss(run, label, r0, r1):
    return {"tick": run * 1000 + 1, "episode": run - 1, "kind": "missing",
            "payload": {"label": label, "r_before": r0, "r_after": r1}}


def test_a2_classes_from_what_the_test_runs_did_to_each_landmark():
    rec = _a_record({"L1": 1.0, "L2": 0.6, "L3": 0.5, "L4": 0.9, "L5": 1.0, "L6": 0.7,
                     "L7": 0.8}, first_met={"L5": 11, "L6": 13})
    ev = [
        # L1: nothing in the test runs
        _enc(12, "L2", 0.02, 0.2, 0.4), _enc(12, "L2", 0.01, 0.4, 0.6),  # twice in one run
        _enc(13, "L3", 0.30, 0.5, 0.3), _enc(13, "L3", 0.01, 0.3, 0.5),  # after a displacement
        _enc(14, "L4", 0.03, 0.7, 0.9),  # the run's first meeting confirms
        _enc(15, "L5", None, 1.0, 1.0),  # met, never compared
        _enc(13, "L6", None, 1.0, 1.0, new=True), _enc(16, "L6", 0.2, 1.0, 0.7),  # new in test
        _enc(17, "L7", 0.1, 1.0, 0.8), _miss(18, "L8", 1.0, 0.1),  # L7 one small violation
    ]
    got = ca.explain(rec, ev, D_THR, unstored=frozenset({11}))
    assert set(got) == {"a1_top", "a2", "a2_median", "a2_ratio"}
    parts = dict(p.split(": ", 1) for p in got["a2"].split(ct.SEP))
    assert {k: v.split(" ")[0] for k, v in parts.items()} == {
        ca.NOT_TESTED: "L1", ca.SEVERAL: "L2,", ca.SAME_RUN: "L3,", ca.REPLACED: "L4,",
        ca.UNCOMPARED: "L5", ca.FIRST_IN_TEST: "L6", ca.TOO_FEW: "L7"}
    assert "run 12: 2 confirmations, r 0.20 -> 0.60" in parts[ca.SEVERAL]
    assert "first met in run 11, which stored no sequence" in parts[ca.UNCOMPARED]
    assert "1 violating meeting in 1 of 10 test runs, largest d = 0.10" in parts[ca.TOO_FEW]
    # a1_top: the landmarks at r = 1 tie with L10 (each with its own cause)
    assert ct.kinds(got["a1_top"]) == [ca.TIE]
    assert "L1 at r = 1.00" in got["a1_top"] and ca.UNCOMPARED in got["a1_top"]
    # the ratio's median of the unstable is above 0.15: the landmarks above it
    assert ca.TOO_FEW in ct.kinds(got["a2_ratio"])


def test_a_missing_verdict_retracted_in_its_run_is_neither_a_violation_nor_a_confirmation():
    rec = _a_record({"L2": 0.8})
    seen = _enc(12, "L2", 0.01, 0.1, 0.8) | {"tick": 13000}
    seen["payload"]["retracted"] = True  # r 0.8 -> 0.1 at the verdict, back to 0.8
    ev = [_enc(11, "L2", 0.1, 1.0, 0.8), _miss(12, "L2", 0.8, 0.1), seen]
    assert ca.without_retracted(ev) == [ev[0], seen | {"payload": seen["payload"] | {
        "r_before": 0.8}}]
    got = ca.explain(rec, ev, D_THR)["a2"]
    assert got == ct.cause(ca.TOO_FEW, "L2 (1 violating meeting in 2 of 10 test runs, "
                           "largest d = 0.10, r = 0.80)")


def test_a1_l10_lowered_and_readout_classes():
    rec = _a_record({"L10": 0.5, "L3": 0.7})
    rec["r_per_run"][9][9] = 1.0  # L10 at 1 after the training
    ev = [_miss(12, "L10", 1.0, 0.5), _enc(14, "L3", 0.1, 1.0, 0.7)]
    got = ca.explain(rec, ev, D_THR)
    assert ct.kinds(got["a1"]) == [ca.L10_MISSING]
    assert "runs [12]" in got["a1"] and "r 1.00 after training -> 0.50" in got["a1"]
    assert ct.kinds(got["a1_top"]) == [ca.ABOVE]

    tie = _a_record()
    c = tie["readouts"]["C"]
    c["dominant"] = "L3"
    for row in c["table"]:
        row["peak"] = 0.4 if row["id"] in ("L3", "L10") else 0.01
    assert ct.kinds(ca.explain(tie, [], D_THR)["a3_dominant"]) == [ca.PEAK_TIE]
    above = copy.deepcopy(tie)
    next(r for r in above["readouts"]["C"]["table"] if r["id"] == "L3")["peak"] = 0.5
    assert ct.kinds(ca.explain(above, [], D_THR)["a3_dominant"]) == [ca.PEAK_ABOVE]
    gone = copy.deepcopy(tie)
    gone["readouts"]["C"].update(angle_error_deg=40.0)
    next(r for r in gone["readouts"]["C"]["table"] if r["id"] == "L10")["peak"] = None
    got = ca.explain(gone, [], D_THR)
    assert ct.kinds(got["a3"]) == [ca.NO_L10] and "angle error 40 deg" in got["a3"]

    bad = _a_record()
    bad["readouts"]["A"].update(modes=2, skew_peaks=3.0)
    bad["readouts"]["C"].update(angle_error_deg=20.0)
    bad["violation_drops"] = 0.75
    got = ca.explain(bad, [], D_THR)
    assert ct.kinds(got["a4"]) == [ca.MULTIMODAL]
    assert ct.kinds(got["a3"]) == [ca.MODE_OFF]
    assert got["a5"] == ct.cause(ca.SKEW, "A 3.00, C 2.50")
    assert got["a6"] == ct.cause(ca.NO_DROP, "25 % of the violating encounters")


# ----------------------------------------------------------------------------- (b)


def _b_record(ended):
    """Seed whose missing/dwell searches ended as ``ended[θ]`` (None: reached ε)."""
    conds = {}
    for th in THETAS:
        e = ended.get(th)
        conds[condition_key("missing", "dwell", th)] = {
            "case": "missing", "reading": "dwell", "theta": th, "searched": True,
            "landmark": 7, "ended": e or "confident", "con_end": 0.42 if e else 0.7,
            "duration": 3.5 if e else 20.0, "t_eps": None if e else 20.0}
    return {"seed": 1, "protocol": {"train_runs": FULL.train_runs, "window": 120.0,
                                    "first_timeout": None, "timeout": None},
            "conditions": conds}


def _b_search(*labels, missing=()):
    start = {"tick": 10, "episode": 21, "kind": "search",
             "payload": {"phase": "start", "landmark": 7, "x": -1.5, "y": 0.0}}
    ev = [start] + [{"tick": 11 + i, "episode": 21, "kind": "encounter",
                     "payload": {"label": n}} for i, n in enumerate(labels)]
    ev += [{"tick": 20, "episode": 21, "kind": "missing", "payload": {"label": n}}
           for n in missing]
    return ev, (-2.6, 0.0)


def test_b1_classes_from_how_the_search_ended():
    rec = _b_record({4.0: "odour", 8.0: "odour", 16.0: "timeout"})
    keys = [condition_key("missing", "dwell", th) for th in THETAS]
    got = cb.explain(rec, {keys[0]: _b_search("F3", missing=["M1"]),
                           keys[1]: _b_search("F3", missing=["M1"]),
                           keys[2]: _b_search("N1", "N2", "N1")})
    assert list(got) == ["b1[missing/dwell]"]  # no other case or reading was run
    text = got["b1[missing/dwell]"]
    assert ct.kinds(text) == [cb.ODOUR, cb.TIMEOUT]
    assert ("θ = 4, 8 s: after 3.5 s, con 0.42, started 1.10 m from the feeder, met F3, "
            "missing M1") in text
    assert "θ = 16 s: after 3.5 s, con 0.42, started 1.10 m from the feeder, met N1 N2 " \
        "(3 meetings)" in text
    others = _b_record({4.0: "window_cap", 8.0: "episode_end"})
    text = cb.explain(others, {keys[0]: _b_search()})["b1[missing/dwell]"]
    assert ct.kinds(text) == [cb.WINDOW_CAP, cb.EPISODE_END]
    assert "θ = 4 s: after 3.5 s, con 0.42, started 1.10 m from the feeder, met no landmark" \
        in text
    assert cb.explain(_b_record({}), {}) == {}


# ----------------------------------------------------------------------------- (c)

R, S, LAST = 6, 7, 8  # removal, restoration, last run; baseline runs 2-5


def _c_record(trt, searches=None, anchors_monotone=True, closest=0.3, t_roi=None,
              straight=0.9):
    base, sd = baseline_stats(trt, R)
    t_roi = t_roi or [5.0] * 4 + [5.0, 12.0, 9.0, 6.0]
    searches = [{"cause": "missing", "end": "confident", "start_tick": 6000,
                 "anchors": [[-1.5, 0.0, "start"], [-1.2, 0.0, "propagate"]]}] \
        if searches is None else searches
    return {"seed": 1, "trace": "none.h5", "runs": LAST, "remove_run": R, "restore_run": S,
            "nest_feeder": 2.6, "trt": trt, "baseline": base, "baseline_sd": sd,
            "norm_trt": normalised(trt, base), "t_roi": t_roi,
            "d_roi": [a / b for a, b in zip(t_roi, trt, strict=True)],
            "straightness": [0.95] * 4 + [straight] + [0.9] * 3, "searches": searches,
            "anchors_monotone": anchors_monotone, "closest_nest": closest}


def _seconds(avoid=1.0, memory=15.0, search=0.0):
    return {"explore": 0.0, "vector": 1.0, "memory": memory, "search": search,
            "feeder_approach": 2.0, "avoid": avoid}


def _runs(events=None, seconds=None):
    secs = {k: _seconds() for k in range(LAST)} | (seconds or {})
    return cc.Runs(events or {}, secs, feeder=(-2.6, 0.0))


def _c_search(run, ended, dur, *labels, anchors=1):
    ev = [{"tick": 6000, "episode": run - 1, "kind": "missing",
           "payload": {"label": "M2", "x": -1.2, "y": -0.2}},
          {"tick": 6000, "episode": run - 1, "kind": "search",
           "payload": {"phase": "start", "cause": "missing" if run == R else "low_confidence",
                       "x": -1.5, "y": 0.0}}]
    ev += [{"tick": 6000, "episode": run - 1, "kind": "search_anchor", "payload": {}}] * anchors
    ev += [{"tick": 6001 + i, "episode": run - 1, "kind": "encounter",
            "payload": {"label": n}} for i, n in enumerate(labels)]
    ev.append({"tick": 6100, "episode": run - 1, "kind": "search",
               "payload": {"phase": "end", "ended": ended, "con": 0.42, "duration": dur}})
    return ev


def test_c_removal_run_search_classes():
    quick = [{"cause": "missing", "end": "odour", "start_tick": 6000,
              "anchors": [[-1.5, 0.0, "start"]]}]
    rec = _c_record([60, 18, 18, 18, 18, 19, 30, 20], searches=quick, anchors_monotone=False,
                    closest=1.5, t_roi=[5.0] * 5 + [5.5, 9.0, 6.0])
    got = cc.explain(rec, _runs({R - 1: _c_search(R, "odour", 3.2, "F3"),
                                 S - 1: _c_search(S, "confident", 9.0, anchors=3)}))
    odour = cc.SEARCH_END["odour"].format(R=R)
    for name in ("c1", "c2", "c6t_rise"):
        assert ct.kinds(got[name]) == [odour], name
    assert ("after 3.2 s at con 0.42, started 1.10 m from the feeder, 1 anchor, met F3, "
            "TRT 19.0 s against baseline 18.0 s") in got["c1"]
    assert "ROI 5.5 s against 5.0 s in run 5" in got["c6t_rise"]
    assert ct.kinds(got["c5"]) == [cc.EARLY_END.format(R=R)] == ct.kinds(got["c5_anchors"])
    assert ct.kinds(got["c5_closest"]) == [cc.NOT_NEAR.format(R=R, share=0.4)]

    none = _c_record([60, 18, 18, 18, 18, 19, 15, 14], searches=[], anchors_monotone=False)
    got = cc.explain(none, _runs())
    assert ct.kinds(got["c1"]) == [cc.NO_MISSING.format(R=R)]
    missing = {R - 1: [{"tick": 6000, "episode": R - 1, "kind": "missing", "payload": {}}]}
    assert ct.kinds(cc.explain(none, _runs(missing))["c5"]) == [cc.NO_SEARCH.format(R=R)]

    # a slow baseline run: TRT(R) is twice the baseline runs' median, not their mean
    slow = _c_record([60, 18, 18, 18, 80, 40, 30, 20])
    got = cc.explain(slow, _runs(seconds={4: _seconds(avoid=55.0)}))
    assert ct.kinds(got["c1"]) == [cc.BASE_SLOW]
    assert "run 5 took 80.0 s against a median 18.0 s (55.0 s of avoidance" in got["c1"]


def test_c_restoration_slow_runs_and_anchor_classes():
    # baseline SD inflated by run 3: z <= 2 with it, > 2 without it
    rec = _c_record([60, 18, 50, 18, 19, 60, 30, 20])
    got = cc.explain(rec, _runs({S - 1: _c_search(S, "confident", 9.0)}))
    assert ct.kinds(got["c3"]) == [cc.BASE_SD]
    assert "without run 3" in got["c3"]
    # run S fast, without a low-confidence search; its ROI time too short
    fast = _c_record([60, 18, 19, 18, 19, 60, 19, 18], t_roi=[5.0] * 5 + [12.0, 6.0, 5.0])
    got = cc.explain(fast, _runs())
    assert ct.kinds(got["c3"]) == [cc.NO_LC.format(S=S)]
    assert ct.kinds(got["c6t_restored"]) == [cc.NO_LC.format(S=S)]
    got = cc.explain(fast, _runs({S - 1: _c_search(S, "confident", 4.0, "M2", anchors=2)}))
    assert ct.kinds(got["c6t_restored"]) == [cc.LC_QUICK.format(S=S)]
    assert "after 4.0 s" in got["c6t_restored"] and "ROI 6.0 s against 5.0 s" in got[
        "c6t_restored"]
    # run LAST slower than run S, by avoidance; run 5 not straight, by memory-guided detours
    slow = _c_record([60, 18, 18, 18, 30, 60, 30, 35], straight=0.6)
    got = cc.explain(slow, _runs(seconds={LAST - 1: _seconds(avoid=12.0),
                                          R - 2: _seconds(memory=27.0)}))
    assert got["c4"] == ct.cause(cc.EXCESS.format(run=LAST, verb="slowed", what="avoidance"),
                                 "12.0 s against 1.0 s in run 7, TRT 35.0 s against 30.0 s")
    assert ct.kinds(got["c7"]) == [cc.EXCESS.format(run=R - 1, verb="detoured",
                                                   what="memory guidance")]
    assert "27.0 s against 15.0 s in runs 2-4 (median)" in got["c7"]
    # anchors that move away from the nest again
    back = [{"cause": "missing", "end": "timeout", "start_tick": 6000,
             "anchors": [[-1.5, 0.0, "start"], [-0.9, 0.0, "propagate"],
                         [-1.5, 0.0, "unreachable"]]}]
    rec = _c_record([60, 18, 18, 18, 18, 60, 30, 20], searches=back, anchors_monotone=False)
    got = cc.explain(rec, _runs())
    assert got["c5"] == ct.cause(cc.NOT_MONOTONE.format(R=R), "anchor 3 (unreachable) moved "
                                 "from 0.90 to 1.50 m from the nest, search ended by timeout")
    assert "c6_restored" not in got and "c5_closest" not in got


# ----------------------------------------------------------------------------- the report


@pytest.fixture
def reproduce(root):
    path = root / "tools" / "reproduce_paper.py"
    spec = importlib.util.spec_from_file_location("reproduce_paper", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_report_only_rebuilds_the_results_with_the_failing_table(reproduce, tmp_path):
    src, out = tmp_path / "src", tmp_path / "out"
    (src / "c").mkdir(parents=True)
    for seed, r22 in ((1, 60.0), (2, 19.0)):  # seed 2 fails c1; its trace is gone
        rec = _c_record([60, 18, 19, 18, 18, r22, 30, 20]) | {"seed": seed}
        (src / "c" / f"seed_{seed}.json").write_text(json.dumps(rec))
    (src / "results.json").write_text(json.dumps({"wall_seconds_this_call": 12.0}))
    assert reproduce.main(["--report-only", "--from", str(src), "-o", str(out), "-q",
                           "--experiments", "c"]) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["wall_seconds_this_call"] == 12.0 and res["report_source"] == str(src)
    fail = res["experiments"]["c"]["failing"]
    assert "c6_rise" not in fail and fail["c4"]["seeds"] == []
    assert fail["c1"] == {"seeds": [2], "counts": {"no trace to read the cause from": 1},
                          "causes": {"2": "no trace to read the cause from"}}
    md = (out / "results.md").read_text()
    assert "| c1 | 2 (1 of 2) | 1 × no trace to read the cause from |" in md
    assert (out / "c" / "manipulation_fig9_trt.png").exists()
    assert not (src / "c" / "manipulation_fig9_trt.png").exists()
