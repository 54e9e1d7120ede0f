"""Experiment (b), confidence recovery versus θ (synthant.paper.confidence_recovery)."""

import json
import math

import numpy as np
import pytest
from synthant.paper import confidence_recovery as b

from neurosim.trace import Trace

DT = 0.1

# --------------------------------------------------------------------------- extraction


def test_middle_channels_of_arena_c_hues():
    ids = ["N1", "N2", "N3", "M1", "M2", "F1", "F2", "F3"]
    hues = [22.5 + 45.0 * k for k in range(8)]  # M1 157.5, M2 202.5
    chans = [15.0 * k for k in range(24)]
    # each landmark owns the two channels 7.5 deg away; 135 and 180 are ties (22.5 deg)
    assert b.middle_channels(ids, hues, chans) == [10, 11, 13, 14]
    assert b.middle_channels(ids, hues, chans, names=("N1",)) == [1, 2]


def _ev(tick, episode, **payload):
    return {"tick": tick, "episode": episode, "kind": "search", "payload": payload}


def test_extract_search_curve_and_t_eps():
    ticks = np.arange(100, 200)
    con = np.full(100, 0.9)  # the mean r outside searches
    con[111 - 100:130 - 100] = 0.3  # con of ticks 110..128 (one tick late in the group)
    con[121 - 100:130 - 100] = 0.5
    events = [
        _ev(102, 3, phase="start", cause="missing", theta=4.0, con=0.1, landmark=5),  # other
        _ev(105, 3, phase="end", ended="odour", con=0.1, duration=0.3),
        _ev(110, 2, phase="start", cause="low_confidence", theta=8.0, con=0.2, landmark=11),
        _ev(110, 3, phase="start", cause="low_confidence", theta=8.0, con=0.3, landmark=11),
        _ev(130, 3, phase="end", ended="confident", con=0.7, duration=2.0),
    ]
    r = b.extract_search(ticks, con, events, 3, [10, 11], DT, window=5.0)
    assert r["searched"] and r["n_searches"] == 2
    assert (r["kind"], r["theta_used"], r["landmark"], r["ended"]) == (
        "low_confidence", 8.0, 11, "confident")
    assert r["t_eps"] == pytest.approx(2.0) and r["duration"] == pytest.approx(2.0)
    # 0 s: tick 110 (row 111); 1 s: tick 120 (row 121); from 2 s on the end value holds
    assert r["curve"] == pytest.approx([0.3, 0.5, 0.7, 0.7, 0.7, 0.7])


def test_extract_search_never_confident_and_no_search():
    ticks = np.arange(0, 50)
    con = np.full(50, 0.2)
    events = [_ev(10, 0, phase="start", cause="missing", theta=4.0, con=0.2, landmark=13),
              _ev(30, 0, phase="end", ended="odour", con=0.25, duration=2.0)]
    r = b.extract_search(ticks, con, events, 0, [13], DT, window=4.0)
    assert r["t_eps"] is None and r["ended"] == "odour"
    assert r["curve"] == pytest.approx([0.2, 0.2, 0.25, 0.25, 0.25])
    # a search ended above eps for another reason is still not T_eps
    events[1]["payload"].update(ended="timeout", con=0.9)
    assert b.extract_search(ticks, con, events, 0, [13], DT, window=4.0)["t_eps"] is None
    r = b.extract_search(ticks, con, events, 0, [10, 11], DT, window=4.0)
    assert r == {"searched": False, "n_searches": 1}
    # the trace stops during the search: the last recorded value holds
    r = b.extract_search(ticks[:25], con[:25], events[:1], 0, [13], DT, window=4.0)
    assert r["ended"] is None and r["t_eps"] is None and r["curve"] == pytest.approx([0.2] * 5)


# --------------------------------------------------------------------------- criteria


def _seed(t_eps: dict, curve_rise: float = 0.4, searched=True):
    """A per-seed record: t_eps per (case, reading, theta), None = never."""
    conds = {}
    for case in b.CASES:
        for reading in b.READINGS:
            for th in b.THETAS:
                t = t_eps[th]
                curve = [0.2] * 3 + [0.2 + curve_rise] * 3
                conds[b.condition_key(case, reading, th)] = (
                    {"searched": True, "t_eps": t, "curve": curve} if searched
                    else {"searched": False})
    return {"seed": 0, "curve_t": list(range(6)), "conditions": conds}


def test_mann_whitney_direction():
    fast, slow = [1.0, 2.0, 3.0, 4.0, 5.0], [10.0, 11.0, 12.0, math.inf, math.inf]
    assert b.mann_whitney_less(fast, slow) < 0.05
    assert b.mann_whitney_less(slow, fast) > 0.95
    assert b.mann_whitney_less([math.nan], slow) != b.mann_whitney_less([math.nan], slow)


def test_criteria_b2_ordering_holds_and_reverses():
    rng = np.random.default_rng(0)
    good = [_seed({4.0: 40 + rng.random(), 8.0: 20 + rng.random(), 16.0: 10 + rng.random()})
            for _ in range(12)]
    c = b.criteria(good)
    for case in b.CASES:
        for reading in b.READINGS:
            r = c[f"b2[{case}/{reading}]"]
            assert r["holds"] and r["ordered"] and r["p_mann_whitney"] < 1e-3
            assert r["required"] is False
            assert c[f"b1[{case}/{reading}]"]["holds"]
    assert c["b1"] is c["b1[low_confidence/dwell]"]
    json.dumps(c)  # plain JSON
    bad = [_seed({4.0: 10 + rng.random(), 8.0: 20 + rng.random(), 16.0: 40 + rng.random()})
           for _ in range(12)]
    r = b.criteria(bad)["b2[missing/reach]"]
    assert not r["holds"] and not r["ordered"] and r["p_mann_whitney"] > 0.99


def test_criteria_b1_share_and_rise():
    # 2 of 12 never reach eps: 83 % < 90 %
    seeds = [_seed({4.0: 5.0, 8.0: 5.0, 16.0: 5.0}) for _ in range(10)]
    seeds += [_seed({4.0: 5.0, 8.0: None, 16.0: 5.0}) for _ in range(2)]
    r = b.criteria(seeds)["b1"]
    assert not r["holds"]
    assert r["value"]["8"]["share_finite"] == pytest.approx(10 / 12)
    assert r["value"]["4"]["holds"] and not r["value"]["8"]["holds"]
    # runs without a search are left out of the share, and counted
    seeds = [_seed({4.0: 5.0, 8.0: 5.0, 16.0: 5.0}) for _ in range(9)] + [
        _seed({4.0: 5.0, 8.0: 5.0, 16.0: 5.0}, searched=False)]
    r = b.criteria(seeds)["b1"]
    assert r["holds"] and r["value"]["16"]["n_no_search"] == 1
    # a flat median curve does not rise
    r = b.criteria([_seed({4.0: 5.0, 8.0: 5.0, 16.0: 5.0}, curve_rise=0.0)] * 3)["b1"]
    assert not r["holds"] and not r["value"]["4"]["rises"]


def test_figures_write_fig7(tmp_path):
    seeds = [_seed({4.0: 30.0, 8.0: 20.0, 16.0: None}) for _ in range(3)]
    (path,) = b.figures(seeds, tmp_path)
    assert path.exists() and path.stat().st_size > 10_000


# --------------------------------------------------------------------------- branching

TINY = ["episodes.first_timeout=120", "episodes.timeout=120"]


def test_restored_branch_uses_the_new_theta_and_is_deterministic(tmp_path):
    ck = tmp_path / "s1.pkl"
    b.run_leg(2, TINY + ["episodes.count=1"], None, checkpoint=ck)
    sims, traces = [], []
    for k, th in enumerate((4.0, 4.0, 16.0)):
        out = tmp_path / f"branch{k}.h5"
        sims.append(b.run_leg(2, TINY + ["episodes.count=2"]
                              + b.condition_overrides(th, "reach"), out, restore=ck))
        traces.append(out)
    for sim, th in zip(sims, (4.0, 4.0, 16.0), strict=True):
        search = sim.built.modules["contextual"].module.search
        assert search.params.theta_fixed == th and search.params.theta_reading == "reach"
        assert search.start((0.0, 0.0), "missing", 0.1) and search.theta == th
    # the run after the state began properly: robot back at the nest, memory in run 2
    with Trace(traces[0]) as tr:
        assert tr.episodes[0]["index"] == 1
        np.testing.assert_allclose(tr.module("arena", "pose")[0, :2], (2.8, 0.6), atol=0.02)
        a = (tr.module("arena", "pose"), tr.group("confidence"))
    assert sims[0].built.modules["contextual"].module.memory.run == 2
    with Trace(traces[1]) as tr:
        np.testing.assert_array_equal(a[0], tr.module("arena", "pose"))
        np.testing.assert_array_equal(a[1], tr.group("confidence"))
    np.testing.assert_array_equal(sims[0].built.pool, sims[1].built.pool)


@pytest.mark.slow
def test_quick_pipeline(tmp_path):
    r = b.run_seed(1, tmp_path, quick=True)
    assert (tmp_path / "confidence_recovery_s1" / "runs.h5").exists()
    json.dumps(r)
    assert set(r["conditions"]) == {b.condition_key(c, rd, th) for c in b.CASES
                                    for rd in b.READINGS for th in b.THETAS}
    n = len(r["curve_t"])
    for c in r["conditions"].values():
        if c["searched"]:
            assert c["theta_used"] == c["theta"] and len(c["curve"]) == n
    crit = b.criteria([r])
    assert {"b1", "b1[missing/reach]", "b2[low_confidence/dwell]"} <= set(crit)
    (fig,) = b.figures([r], tmp_path)
    assert fig.exists()
