"""Contextual memory core (model.md §1.5, §2, §4, §10 F1-F7): pinned to known answers."""

import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from synthant.memory import (
    GOAL,
    AnswerGrid,
    ContextualMemory,
    MemoryParams,
    answer_from,
    components_from,
    hda_path,
    mixture_density,
    variances,
)

NH = 8
PHI = 2 * np.pi * np.arange(NH) / NH
D = 3 * math.sqrt(2)


def hda(v, offset=0.0):
    """An HDA set holding displacement v (optionally with the accumulator's path-length offset)."""
    return offset + v[0] * np.cos(PHI) + v[1] * np.sin(PHI)


def feat(identity, n=12):
    e = np.full(n, 0.01)
    e[identity % n] = 1.0
    return e / e.sum()


def run_route(m, run, landmarks, feeder=(2.0, 2.0), tick0=0):
    """One run past landmarks [(identity, P)], robot at P − (0.2, 0); ends at the feeder."""
    m.start_run(run)
    prev = np.zeros(2)
    results = []
    for k, (ident, pos) in enumerate(landmarks):
        pos = np.asarray(pos, float)
        g = pos - np.array([0.2, 0.0])
        results.append(m.on_encounter(ident, feat(ident), pos, hda(g - prev), g, tick0 + 10 * k))
        prev = g
    f = np.asarray(feeder, float)
    m.on_goal(hda(f - prev), f, tick0 + 1000)
    return results


# --------------------------------------------------------------------------- parameters, HDA


def test_defaults_follow_spec_and_section_10():
    p = MemoryParams()
    assert (p.N_S, p.N_L, p.rho_WTA, p.tau_reset, p.alpha_tau) == (20, 50, 0.95, 1.2, 0.0023)
    assert p.theta_sel == 0.93 and p.eta == 0.2  # F6, F7
    assert p.lambda_ == 2.0 and p.d_thr == 0.06 and p.reliability_rule == "exp_linear"
    assert MemoryParams.model_validate({"lambda": 3.0}).lambda_ == 3.0
    vg0, vp0 = variances(0.0, p)
    vg1, vp1 = variances(1.0, p)
    assert math.degrees(math.sqrt(vg0)) == pytest.approx(60)
    assert math.degrees(math.sqrt(vg1)) == pytest.approx(10)
    assert math.sqrt(vp0) == pytest.approx(0.5 * D) and math.sqrt(vp1) == pytest.approx(0.05 * D)
    with pytest.raises(ValueError):
        MemoryParams(bogus=1)


def test_through_nest_combination_equals_G_goal_minus_G_j():
    rng = np.random.default_rng(1)
    steps_l = rng.normal(size=(4, 2))
    steps_l2 = rng.normal(size=(5, 2))
    B_l, B_l2 = [hda(s) for s in steps_l], [hda(s) for s in steps_l2]
    G_l, G_l2 = np.cumsum(steps_l, 0), np.cumsum(steps_l2, 0)
    j, g = 2, 3
    np.testing.assert_allclose(hda_path(B_l, j, B_l2, g, same=False), G_l2[g] - G_l[j], atol=1e-12)
    np.testing.assert_allclose(hda_path(B_l, 0, B_l, 3, same=True), G_l[3] - G_l[0], atol=1e-12)
    np.testing.assert_allclose(hda_path(B_l, 3, B_l, 1, same=True), G_l[1] - G_l[3], atol=1e-12)


def test_memory_through_nest_path_for_a_landmark_goal():
    m = ContextualMemory()
    run_route(m, 1, [(0, (0.5, 0.2)), (1, (1.0, 0.4))])
    run_route(m, 2, [(2, (0.3, 1.0)), (3, (0.6, 1.6))])
    a, b = m.ltm
    v, gseq, gidx, through = m.path(a.uid, 1, goal=3)
    assert through and gseq.uid == b.uid and gidx == 1
    # F1: V = P_goal − P_j ; equals (G_goal − G_j) corrected by the two perception offsets
    np.testing.assert_allclose(v, np.array([0.6, 1.6]) - np.array([1.0, 0.4]))
    np.testing.assert_allclose(m.hda_path(a.uid, 1, b.uid, 1), b.segments[1].G - a.segments[1].G,
                               atol=1e-12)
    ans = m.memory_answer(m.recall(feat(1), tick=0), goal=3)
    assert len(ans.components) == 1 and ans.components[0].through_nest
    assert ans.next_identity is None
    # same sequence, forward: the feeder path
    v, _, _, through = m.path(a.uid, 0)
    assert not through
    np.testing.assert_allclose(v, np.array([2.0, 2.0]) - np.array([0.5, 0.2]))


# --------------------------------------------------------------------------- STM / LTM


def test_stm_ring_buffer_overwrites_oldest():
    m = ContextualMemory(MemoryParams(N_S=3))
    m.start_run(1)
    for k in range(5):
        m.on_encounter(k, feat(k), [k, 0], hda([1, 0]), [k, 0], tick=k)
    assert [s.identity for s in m.stm] == [2, 3, 4]
    m.on_goal(hda([1, 0]), [5, 0], tick=9)
    # the goal segment is one more STM entry, so it overwrites the oldest too
    assert [s.identity for s in m.ltm[0].segments] == [3, 4, GOAL]
    # G is stored, not derived: after an overwrite Σ B ≠ G
    assert m.ltm[0].segments[-1].G[0] == 5


def test_consecutive_duplicate_not_appended_but_refreshes_t_ret():
    m = ContextualMemory()
    m.start_run(4)
    r1 = m.on_encounter(7, feat(7), [1, 1], hda([1, 1]), [1, 1], tick=1)
    r2 = m.on_encounter(7, feat(7), [1, 1], hda([0, 0]), [1, 1], tick=50)
    assert r1.stored and not r2.stored
    assert len(m.stm) == 1 and m.t_ret[7] == 4


def test_stm_to_ltm_at_feeder_and_fifo_forgetting():
    m = ContextualMemory(MemoryParams(N_L=3))
    for run in range(1, 6):
        run_route(m, run, [(run, (0.5, 0.5))])
        assert len(m.stm) == 0
        assert m.ltm[-1].acq_run == run and m.ltm[-1].segments[-1].is_goal
    assert [q.acq_run for q in m.ltm] == [3, 4, 5] and m.forgotten == 2
    assert 1 not in m.expectations() and 5 in m.expectations()
    np.testing.assert_allclose(m.feeder_vector(), [2, 2])


def test_goal_without_landmarks_still_stores_the_feeder_vector():
    m = ContextualMemory()
    m.start_run(1)
    m.on_goal(hda([1.5, 0.5]), [1.5, 0.5], tick=3)
    assert len(m.ltm) == 1 and len(m.ltm[0].segments) == 1
    np.testing.assert_allclose(m.feeder_vector(), [1.5, 0.5])


def test_new_segment_inherits_identity_reliability():
    m = ContextualMemory()
    run_route(m, 1, [(0, (1, 1))])
    res = run_route(m, 2, [(0, (2.5, 0.5))])[0]  # moved: violation
    assert res.violation and res.r_after < 1
    r = m.reliability(0)
    run_route(m, 3, [(0, (2.5, 0.5))])  # the moved position is now the expectation: confirmed
    assert m.reliability(0) == pytest.approx(min(1, r + 0.2))


# --------------------------------------------------------------------------- recall and chaining


def test_recall_selects_identity_and_trigger_reset_and_decay():
    p = MemoryParams()
    m = ContextualMemory(p)
    run_route(m, 1, [(0, (0.5, 0.5)), (1, (1.0, 1.0)), (2, (1.5, 1.5))])
    run_route(m, 2, [(1, (1.0, 1.0)), (3, (1.2, 0.2))])
    rec = m.recall(feat(1), tick=100)
    assert sorted((r.uid, r.index) for r in rec) == [(0, 1), (1, 0)]
    assert all(r.identity == 1 and r.match == pytest.approx(1.0) for r in rec)
    seq0, seq1 = m.ltm
    assert seq0.segments[2].tau == p.tau_reset and m.tau(seq0.segments[2], 100) == 1.2
    assert m.tau(seq1.segments[1], 100) == 1.2
    half = math.log(0.5) / math.log(1 - p.alpha_tau)
    assert half / 30 == pytest.approx(10, rel=0.02)  # half-life ≈ 10 s at 30 Hz
    assert m.tau(seq0.segments[2], 100 + round(half)) == pytest.approx(1.1, abs=1e-3)
    assert m.tau(seq0.segments[0], 100) == 1.0
    m.start_run(3)
    assert m.tau(seq0.segments[2], 100) == 1.0


def test_f6_selection_on_unboosted_match():
    # two features whose match (0.9) is below θ_sel = 0.93 but × τ = 1.2 would exceed it
    e_a = np.zeros(10)
    e_a[0] = 1.0
    e_b = np.zeros(10)
    e_b[0], e_b[1] = 0.5, 0.5
    match = 1 - np.abs(e_a - e_b).sum() / 10
    assert match == pytest.approx(0.9) and match * 1.2 > 0.93
    m = ContextualMemory()
    m.start_run(1)
    m.on_encounter(0, e_a, [0.5, 0], hda([0.3, 0]), [0.3, 0], tick=0)
    m.on_encounter(1, e_b, [1.0, 0], hda([0.5, 0]), [0.8, 0], tick=5)
    m.on_goal(hda([1, 0]), [1.8, 0], tick=9)
    m.recall(e_a, tick=10)  # boosts segment 1 (identity 1)
    rec = m.recall(e_a, tick=11)
    assert [r.identity for r in rec] == [0]


def test_rho_wta_drops_weaker_collectors():
    m = ContextualMemory()
    run_route(m, 1, [(0, (0.5, 0.5)), (1, (1.0, 1.0))])
    run_route(m, 2, [(1, (1.0, 1.0))])
    m.ltm[1].segments[0].tau, m.ltm[1].segments[0].tau_tick = 1.2, 0
    rec = m.recall(feat(1), tick=0, chain=False)
    assert [(r.uid, r.index) for r in rec] == [(1, 0)]


# --------------------------------------------------------------------------- mixture (eqs. 1-10)


def test_mixture_sums_to_one_and_single_mode_is_the_mean():
    p = MemoryParams()
    grid = AnswerGrid.from_params(p)
    assert grid.gamma.size == 360 and grid.psi.size == 101 and grid.psi[-1] == pytest.approx(D)
    v = 1.7 * np.array([math.cos(math.radians(35)), math.sin(math.radians(35))])
    v = grid.psi[40] * v / np.linalg.norm(v)  # on a grid point
    comps = components_from([v], [0.7], [3], p)
    ans = answer_from(comps, grid)
    assert ans.density.sum() == pytest.approx(1, abs=1e-6)
    assert ans.mode[0] == pytest.approx(math.radians(35), abs=1e-9)
    assert ans.mode[1] == pytest.approx(grid.psi[40], abs=1e-9)
    assert ans.mean[0] == pytest.approx(math.radians(35), abs=1e-6)


def test_mixture_weights_by_retention_time_and_reliability():
    p = MemoryParams()
    grid = AnswerGrid.from_params(p)
    a, b = np.array([1.0, 0.0]), np.array([0.0, 2.0])
    comps = components_from([a, b], [0.9, 0.05], [1, 9], p)  # recent but unreliable vs reliable
    assert [c.weight for c in comps] == pytest.approx([0.1, 0.9])
    ans = answer_from(comps, grid)
    assert ans.dominant == 0 and ans.mode[0] == pytest.approx(0.0)
    # the peak ratio reliable : unreliable for equal weights is ≈ 50 (docs/model.md §2.3)
    eq = components_from([a, b], [0.9, 0.05], [1, 1], p)
    assert 30 < eq[0].peak / eq[1].peak < 80


def test_mixture_far_component_does_not_underflow():
    p = MemoryParams()
    comps = components_from([np.array([100.0, 0])], [1.0], [1], p)
    dens = mixture_density(comps, AnswerGrid.from_params(p))
    assert np.isfinite(dens).all() and dens.sum() == pytest.approx(1)


def test_memory_answer_expected_next_landmark_and_mean_r_option():
    m = ContextualMemory(MemoryParams(path_weight="mean_r"))
    run_route(m, 1, [(0, (0.5, 0.5)), (1, (1.0, 1.2)), (2, (1.5, 1.5))])
    ans = m.memory_answer(m.recall(feat(0), tick=0))
    assert ans.next_identity == 1
    np.testing.assert_allclose(ans.next_position, [1.0, 1.2])
    c = ans.components[0]
    np.testing.assert_allclose(c.vector, np.array([2.0, 2.0]) - np.array([0.5, 0.5]))
    ans2 = m.memory_answer(m.recall(feat(2), tick=0))
    assert ans2.next_identity is None  # next is the goal
    assert m.memory_answer([]).density is None


# --------------------------------------------------------------------------- eq. 12


def known(m, ident=0, P=(1.0, 1.0)):
    run_route(m, 1, [(ident, P)])
    m.start_run(2)


def encounter_at(m, P, tick, ident=0):
    P = np.asarray(P, float)
    return m.on_encounter(ident, feat(ident), P, hda(P), P, tick)


def test_eq12_decay_at_d_half():
    m = ContextualMemory()
    known(m)
    m.r[0] = 0.8
    res = encounter_at(m, [1.0 + 0.5 * D, 1.0], tick=5)
    assert res.d == pytest.approx(0.5) and res.violation
    assert res.r_after == pytest.approx(0.8 * math.exp(-1))


def test_eq12_linear_growth_capped():
    m = ContextualMemory(MemoryParams(confirm="per_encounter"))
    known(m)
    m.r[0] = 0.5
    res = encounter_at(m, [1.0 + 0.06 * D, 1.0], tick=5)  # d = d_thr: still a confirmation
    assert res.d == pytest.approx(0.06) and not res.violation
    assert res.r_after == pytest.approx(0.7)
    assert encounter_at(m, [1.0, 1.0], tick=50).r_after == pytest.approx(0.9)
    assert encounter_at(m, [1.0, 1.0], tick=90).r_after == 1.0


def test_eq12_confirms_once_per_run_and_decays_at_every_violation():
    m = ContextualMemory()  # confirm: per_run
    known(m)
    m.r[0] = 0.1
    assert encounter_at(m, [1.0, 1.0], tick=5).r_after == pytest.approx(0.3)
    assert encounter_at(m, [1.0, 1.0], tick=50).r_after == pytest.approx(0.3)  # the same run
    moved = [1.0 + 0.5 * D, 1.0]
    assert encounter_at(m, moved, tick=60).r_after == pytest.approx(0.3 * math.exp(-1))
    assert encounter_at(m, moved, tick=70).r_after == pytest.approx(0.3 * math.exp(-2))
    again = ContextualMemory.from_state(m.state())  # the run's confirmations survive a checkpoint
    assert encounter_at(again, [1.0, 1.0], tick=80).r_after == pytest.approx(0.3 * math.exp(-2))
    again.start_run(again.run + 1)
    assert encounter_at(again, [1.0, 1.0], tick=90).r_after == pytest.approx(
        0.3 * math.exp(-2) + 0.2)


def test_eq12_fires_once_per_encounter_event():
    m = ContextualMemory()
    known(m)
    first = encounter_at(m, [3.0, 1.0], tick=7)
    again = encounter_at(m, [3.0, 1.0], tick=7)  # the same event reported on a later poll
    assert again.duplicate_event and m.reliability(0) == first.r_after
    assert first.r_after == pytest.approx(math.exp(-2 * 2.0 / D))


def test_f1_unmoved_landmark_gives_its_perception_error():
    m = ContextualMemory()
    run_route(m, 1, [(0, (1.0, 1.0)), (1, (1.5, 0.8))])
    rng = np.random.default_rng(0)
    res = []
    for run in range(2, 6):
        jit = rng.normal(scale=0.04, size=(2, 2))
        res += run_route(m, run, [(0, (1.0, 1.0) + jit[0]), (1, (1.5, 0.8) + jit[1])])
    for r in res:
        assert not r.violation and r.r_after == 1.0
        assert r.d * D < 0.25
    # the robot stood 0.2 m from the landmark: G would have given a false discrepancy
    assert np.linalg.norm(m.ltm[-1].segments[0].G - m.ltm[-1].segments[0].P) == pytest.approx(0.2)


def test_low_confidence_flag_uses_r_before():
    m = ContextualMemory()
    known(m)
    m.r[0] = 0.4
    res = encounter_at(m, [1.0, 1.0], tick=3)
    assert res.low_confidence and res.r_before == 0.4 and res.r_after == pytest.approx(0.6)
    assert not encounter_at(m, [1.0, 1.0], tick=40).low_confidence


def test_first_encounter_sets_r_one_without_update():
    m = ContextualMemory()
    m.start_run(1)
    res = encounter_at(m, [1.0, 1.0], tick=0, ident=5)
    assert res.new_identity and res.d is None and res.r_after == 1.0 and not res.low_confidence


# --------------------------------------------------------------------------- missing (F2-F4)


def walk(m, points, perceived_at=(), odour_from=None):
    """check_missing along ``points``, one tick each; the odour is on from tick ``odour_from``."""
    out = []
    for t, pt in enumerate(points):
        out += m.check_missing(pt, t, perceived=[0] if t in perceived_at else [],
                               odour=odour_from is not None and t >= odour_from)
    return out


def pass_unseen(m, tick):
    """Come near the expected place (1, 1) of identity 0 and leave it unseen: what is missing."""
    m.check_missing((1.0 + 0.9 * m.p.missing_radius * m.p.r_det, 1.0), tick=tick)
    return m.check_missing((1.0 + m.p.r_det + m.p.hysteresis + 0.01, 1.0), tick=tick + 1)


LINE = [(x, 1.0) for x in np.linspace(0.0, 2.0, 81)]  # passes through (1, 1)


def test_missing_counts_d_one_once_per_identity_per_run():
    m = ContextualMemory()
    known(m)
    miss = walk(m, LINE)
    assert len(miss) == 1 and miss[0].missing and miss[0].d == 1.0
    assert m.reliability(0) == pytest.approx(math.exp(-2))
    assert walk(m, LINE[::-1]) == []  # F3: not again this run
    m.start_run(3)
    assert len(walk(m, LINE)) == 1
    assert m.reliability(0) == pytest.approx(math.exp(-4))


def test_missing_not_fired_when_perceived_or_not_approached():
    m = ContextualMemory()
    known(m)
    assert walk(m, LINE, perceived_at={31}) == []  # hysteresis still open on entry counts
    m.start_run(3)
    passing = [(x, 1.0 + 0.8 * 0.3 + 0.01) for x in np.linspace(0, 2, 81)]  # just outside 0.8 r_det
    assert walk(m, passing) == []
    m.start_run(4)
    miss = []
    for t, pt in enumerate(LINE):
        if t == 40:
            encounter_at(m, [1.0, 1.0], tick=t)
        miss += m.check_missing(pt, t)
    assert miss == []


def test_missing_in_the_odour_starts_no_approach_but_judges_an_open_one():
    """F2 starts no approach in FEEDER_APPROACH; ``resolve`` still judges one begun before."""
    odour_from = 35  # LINE comes within 0.8 r_det of (1, 1) at tick 31 and leaves at tick 55
    m = ContextualMemory()
    known(m)
    miss = walk(m, LINE, odour_from=odour_from)
    assert len(miss) == 1 and miss[0].missing  # judged while the odour is on
    m = ContextualMemory(MemoryParams(missing_in_odour="pause"))
    known(m)
    # the run "ends at the feeder" with the approach open
    assert walk(m, LINE, odour_from=odour_from) == []
    assert walk(m, [(2.0, 1.0)]) != []  # and it is judged once the odour is gone
    m = ContextualMemory()
    known(m)
    # entering the expected place inside the odour starts nothing, in either mode
    assert walk(m, LINE, odour_from=0) == []
    assert walk(m, LINE[60:]) == []


def test_missing_checks_every_known_identity():
    m = ContextualMemory()
    run_route(m, 1, [(0, (0.6, 1.0)), (1, (1.4, 1.0))])
    m.start_run(2)
    miss = walk(m, LINE)
    assert sorted(x.identity for x in miss) == [0, 1]


# --------------------------------------------------------------------------- Rule B


def test_rule_b_reproduces_table_one_reciprocals():
    m = ContextualMemory(MemoryParams(reliability_rule="frequency"))
    known(m)
    for k in range(1, 30):
        res = encounter_at(m, [3.0, 2.5], tick=10 * k)  # far from the expectation: o = 0
        assert res.r_after == pytest.approx(1 / (k + 1))
    m2 = ContextualMemory(MemoryParams(reliability_rule="frequency"))
    known(m2)
    for k in range(8):
        encounter_at(m2, [1.0, 1.0], tick=10 * k)
    encounter_at(m2, [3.0, 2.5], tick=1000)
    assert m2.reliability(0) == pytest.approx(0.9)
    # Rule A is the default and does not give 1/(k+1)
    m3 = ContextualMemory()
    known(m3)
    assert encounter_at(m3, [3.0, 2.5], tick=1).r_after != pytest.approx(0.5)


def test_rule_b_missing_counts_as_violation():
    m = ContextualMemory(MemoryParams(reliability_rule="frequency"))
    known(m)
    walk(m, LINE)
    assert m.reliability(0) == pytest.approx(0.5)


# --------------------------------------------------------------------------- readout, state


def test_landmark_readout_components():
    m = ContextualMemory()
    run_route(m, 1, [(0, (0.5, 0.5)), (1, (1.0, 1.0))])
    comps = m.landmark_components({0: (0.5, 0.5), 1: (1.5, 1.0)})
    np.testing.assert_allclose(comps[0].vector, [2.0, 2.0])
    np.testing.assert_allclose(comps[1].vector, [2.5, 2.0])  # moved L1: a wrong estimate


def same(a, b):
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b)
    return a == b


def test_state_round_trip_is_picklable_and_behaves_the_same():
    m = ContextualMemory(MemoryParams(N_S=4, **{"lambda": 1.5}))
    run_route(m, 1, [(0, (0.5, 0.5)), (1, (1.0, 1.0))])
    m.start_run(2)
    encounter_at(m, [2.0, 0.3], tick=5)
    m.recall(feat(1), tick=6)
    walk(m, LINE[:30])
    m2 = ContextualMemory.from_state(pickle.loads(pickle.dumps(m.state())))
    assert m2.p == m.p and m2.p.lambda_ == 1.5
    for mm in (m, m2):
        mm.check_missing((1.0, 1.0), 31)
        mm.on_goal(hda([1, 1]), [2, 2], tick=40)
    a, b = m.state(), m2.state()
    assert same(a, b)
    np.testing.assert_array_equal(m.memory_answer().density, m2.memory_answer().density)
    m3 = ContextualMemory.from_state(m.state())
    assert encounter_at(m3, [1.0, 1.0], tick=40, ident=1).duplicate_event is False
    encounter_at(m, [1.0, 1.0], tick=41, ident=1)
    m4 = ContextualMemory.from_state(m.state())
    assert encounter_at(m4, [1.0, 1.0], tick=41, ident=1).duplicate_event


# --------------------------------------------------------------------------- invariants


ident = st.integers(0, 5)
coord = st.floats(-5, 5, allow_nan=False)
event = st.tuples(st.sampled_from(["enc", "goal", "walk", "run"]), ident, coord, coord)


@settings(max_examples=60, deadline=None)
@given(events=st.lists(event, max_size=40),
       rule=st.sampled_from(["exp_linear", "frequency"]),
       weight=st.sampled_from(["eq10", "mean_r"]),
       mode=st.sampled_from(["segment_last_seen", "sequence_acq"]))
def test_reliability_bounded_and_answer_is_a_distribution(events, rule, weight, mode):
    p = MemoryParams(N_S=5, N_L=4, reliability_rule=rule, path_weight=weight, t_ret_mode=mode,
                     angle_step_deg=10, distance_step=0.1)
    m = ContextualMemory(p)
    m.start_run(1)
    run = 1
    for t, (kind, i, x, y) in enumerate(events):
        if kind == "enc":
            m.on_encounter(i, feat(i), [x, y], hda([x, y]), [x, y], t)
        elif kind == "goal":
            m.on_goal(hda([x, y]), [x, y], t)
        elif kind == "walk":
            m.check_missing([x, y], t)
        else:
            run += 1
            m.start_run(run)
        assert all(0.0 <= r <= 1.0 for r in m.r.values())
        for goal in (None, (i + 1) % 6):
            ans = m.memory_answer(m.recall(feat(i), t), goal=goal)
            if ans.density is not None:
                assert np.isfinite(ans.density).all() and (ans.density >= 0).all()
                assert ans.density.sum() == pytest.approx(1, abs=1e-6)
                assert sum(c.weight for c in ans.components) == pytest.approx(1)


def test_a_missing_verdict_is_undone_when_the_landmark_is_seen_in_place_that_run():
    m = ContextualMemory()
    known(m)  # identity 0 expected at (1, 1)
    m.start_run(m.run + 1)
    m.r[0] = 0.8
    (miss,) = pass_unseen(m, tick=10)
    assert miss.missing and m.reliability(0) == pytest.approx(0.8 * math.exp(-2))
    res = encounter_at(m, [1.0, 1.0], tick=20)  # there after all (e.g. its channel blocked)
    assert res.retracted and not res.low_confidence
    assert res.r_after == pytest.approx(1.0)  # 0.8 restored, then the run's confirmation
    m.start_run(m.run + 1)  # a verdict of an earlier run stands
    assert len(pass_unseen(m, tick=30)) == 1
    m.start_run(m.run + 1)
    later = encounter_at(m, [1.0, 1.0], tick=40)
    assert not later.retracted and later.r_after == pytest.approx(math.exp(-2) + 0.2)


def test_a_landmark_confirmed_in_a_run_is_not_missing_in_that_run():
    m = ContextualMemory()
    known(m)
    m.start_run(m.run + 1)
    assert not encounter_at(m, [1.0, 1.0], tick=5).violation
    assert pass_unseen(m, tick=10) == []
    m.start_run(m.run + 1)
    assert len(pass_unseen(m, tick=20)) == 1
