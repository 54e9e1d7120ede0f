"""The modified Lévy search core (synthant.levy): flight-length law and state machine."""

import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats
from synthant.levy import (
    LevyParams,
    LevySearch,
    levy_cdf,
    levy_fisher_information,
    levy_lengths,
    levy_median,
    levy_mle_mu,
)
from synthant.sensors import wrap_angle

DT = 1 / 30


def unicycle(search, pos, heading, ticks, **step_kw):
    """Drive a noiseless unicycle towards the search's targets; returns poses and commands.

    The robot turns by the steering primitive of §1.2 (the steering circuit's job in the
    system): e = wrap(bearing of T − heading), ω = ω_max sin e, v = v0 max(0.2, cos e),
    standing still for a zero target.
    """
    pos = np.array(pos, dtype=float)
    poses, cmds = [], []
    for _ in range(ticks):
        cmd = search.step(pos, dt=DT, **step_kw)
        cmds.append(cmd)
        if cmd.phase in ("done", "idle"):
            break
        tx, ty = cmd.target
        if tx != 0.0 or ty != 0.0:
            e = wrap_angle(math.atan2(ty, tx) - heading)
            heading += 2.0 * math.sin(e) * DT
            v = 0.15 * max(0.2, math.cos(e))
            pos = pos + v * DT * np.array([math.cos(heading), math.sin(heading)])
        poses.append((*pos, heading))
    return np.array(poses), cmds


def pinned(search, position, ticks, **kw):
    """Step with the robot held at ``position`` (teleported there every tick)."""
    cmds = []
    for _ in range(ticks):
        cmds.append(search.step(position, dt=DT, **kw))
        if cmds[-1].phase == "done":
            break
    return cmds


def follow_anchor(search, ticks):
    """Step with the robot always at the current anchor: no transit, only windows."""
    for _ in range(ticks):
        a = search.anchor
        cmd = search.step(a, dt=DT)
        if cmd.phase == "done":
            return cmd
    return None


# --------------------------------------------------------------------------- sampler


def test_sampler_bounds_and_scalar():
    rng = np.random.default_rng(1)
    x = levy_lengths(rng, 200_000)
    assert x.shape == (200_000,)
    assert x.min() >= 0.05 and x.max() <= 1.5
    # the support is filled to both ends
    assert x.min() < 0.0501 and x.max() > 1.45
    # without n: one length, the inverse transform of one uniform (μ = 2 closed form)
    u = np.random.default_rng(4).random()
    one = levy_lengths(np.random.default_rng(4))
    assert np.shape(one) == () and one == pytest.approx(0.05 / (1.0 - u * (1.0 - 0.05 / 1.5)))
    for mu in (1.0, 1.5, 3.0):
        y = levy_lengths(rng, 10_000, mu=mu, l_min=0.1, l_max=2.0)
        assert y.min() >= 0.1 and y.max() <= 2.0
    with pytest.raises(ValueError):
        levy_lengths(rng, 3, l_min=1.0, l_max=0.5)


def test_median_closed_form():
    # μ = 2: F(m) = 1/2 ⇔ m = l_min / (1 − (1 − l_min/l_max)/2) = 0.05 / (31/60) = 3/31 m
    assert levy_median() == pytest.approx(3 / 31, rel=1e-12)
    assert levy_median() == pytest.approx(0.0968, abs=5e-5)  # docs/model.md §3.2
    assert levy_cdf(levy_median()) == pytest.approx(0.5, abs=1e-12)
    n = 100_000
    x = levy_lengths(np.random.default_rng(2), n)
    # the sample median's s.e. is 1/(2 f(m) √n), f the density at the median
    f_m = (1 / levy_median() ** 2) / (1 / 0.05 - 1 / 1.5)
    se = 1 / (2 * f_m * math.sqrt(n))
    assert abs(np.median(x) - 3 / 31) < 4 * se


def test_mle_mu_recovers_two_within_fisher_tolerance():
    n = 100_000
    info = levy_fisher_information(2.0)
    # the truncation lowers the information below the untruncated 1/(μ−1)² = 1
    assert 0.5 < info < 1.0
    # closed form against the variance of ln l in a big sample
    big = levy_lengths(np.random.default_rng(3), 1_000_000)
    assert np.var(np.log(big)) == pytest.approx(info, rel=0.01)
    se = 1 / math.sqrt(n * info)  # 0.0041 for n = 1e5: the spec's "2.00 ± 0.01" is ~2.4 s.e.
    for seed in range(4):
        mu = levy_mle_mu(levy_lengths(np.random.default_rng(10 + seed), n))
        assert abs(mu - 2.0) < 4 * se
    for true_mu in (1.5, 2.5):
        mu = levy_mle_mu(levy_lengths(np.random.default_rng(20), n, mu=true_mu))
        assert abs(mu - true_mu) < 4 / math.sqrt(n * levy_fisher_information(true_mu))


def test_ks_against_analytic_cdf():
    x = levy_lengths(np.random.default_rng(4), 50_000)
    res = stats.kstest(x, levy_cdf)
    assert res.pvalue > 0.01
    # and the test has power: μ = 2.2 draws are rejected against the μ = 2 CDF
    y = levy_lengths(np.random.default_rng(4), 50_000, mu=2.2)
    assert stats.kstest(y, levy_cdf).pvalue < 1e-6
    # the CDF's ends
    assert levy_cdf(0.05) == 0.0 and levy_cdf(1.5) == pytest.approx(1.0)


def test_same_seed_same_lengths():
    a = levy_lengths(np.random.default_rng(7), 100)
    b = levy_lengths(np.random.default_rng(7), 100)
    np.testing.assert_array_equal(a, b)


# --------------------------------------------------------------------------- parameters and θ


def test_params_defaults_and_validation():
    p = LevyParams()
    assert (p.mu, p.l_min, p.l_max, p.R_t, p.eps) == (2.0, 0.05, 1.5, 0.6, 0.6)
    assert (p.theta_miss, p.theta_lc, p.Delta, p.r_nest, p.T_search_max) == (20, 8, 0.3, 0.1, 120)
    assert p.levy_mode == "walk" and p.max_lc_per_run == 1 and p.theta_reading == "dwell"
    with pytest.raises(ValueError):
        LevyParams(l_min=2.0)
    with pytest.raises(ValueError):
        LevyParams(unknown=1)


def test_theta_ordering():
    s = LevySearch()
    assert s.theta_for("missing", 0.1) == 20.0
    # θ_lc·(1 − r/r_low): 8·(1 − 0.1/0.5) = 6.4; floor 1 s at and above r_low
    assert s.theta_for("low_confidence", 0.1) == pytest.approx(6.4)
    assert s.theta_for("low_confidence", 0.45) == 1.0
    assert s.theta_for("low_confidence", 0.9) == 1.0
    rs = np.linspace(0.0, 0.5, 11)
    th = [s.theta_for("low_confidence", r) for r in rs]
    assert all(a >= b for a, b in zip(th, th[1:], strict=False))  # lower confidence → longer
    assert th[0] > th[5]
    assert all(s.theta_for("missing", r) > t for r, t in zip(rs, th, strict=True))
    with pytest.raises(ValueError):
        s.theta_for("other", 0.5)


def test_theta_fixed_overrides_every_kind():
    s = LevySearch(LevyParams(theta_fixed=16.0), np.random.default_rng(0))
    assert s.theta_for("missing", 0.1) == 16.0
    assert s.theta_for("low_confidence", 0.1) == 16.0
    assert s.theta_for("low_confidence", 0.9) == 16.0  # no floor, no r dependence
    with pytest.raises(ValueError):
        s.theta_for("other", 0.5)
    assert s.start((1.0, 0.0), "low_confidence", 0.1) and s.theta == 16.0
    s.new_run()
    assert s.start((1.0, 0.0), "missing", 0.1) and s.theta == 16.0
    s.new_run()
    assert s.start((1.0, 0.0), "missing", 0.1, theta=3.0) and s.theta == 3.0  # explicit wins
    # the dwell reading: windows last the fixed θ
    s = LevySearch(LevyParams(theta_fixed=4.0), np.random.default_rng(0))
    s.start((1.0, 0.0), "missing", 0.1)
    follow_anchor(s, int(8.5 / DT))
    assert np.diff([a.t for a in s.anchors]) == pytest.approx(4.0, abs=2 * DT)
    with pytest.raises(ValueError):
        LevyParams(theta_fixed=0.0)


def test_measured_dwell_is_theta():
    s = LevySearch(LevyParams(), np.random.default_rng(0))
    assert s.start((1.0, 0.0), "low_confidence", 0.25)  # θ = 4 s
    assert s.theta == pytest.approx(4.0)
    follow_anchor(s, int(13.5 / DT))
    times = [a.t for a in s.anchors]
    assert np.diff(times) == pytest.approx(4.0, abs=2 * DT)


# --------------------------------------------------------------------------- anchor


def test_anchor_propagates_to_nest_then_resets():
    s = LevySearch(LevyParams(), np.random.default_rng(0))
    m = (1.2, 0.9)  # |m| = 1.5: five Δ = 0.3 steps reach the nest exactly
    assert s.start(m, "missing", 0.1, theta=1.0)
    follow_anchor(s, int(8.5 / DT))
    anchors = s.anchors
    assert [a.cause for a in anchors[:8]] == ["start"] + ["propagate"] * 5 + ["reset", "propagate"]
    xy = np.array([(a.x, a.y) for a in anchors[:8]])
    radii = np.hypot(xy[:, 0], xy[:, 1])
    np.testing.assert_allclose(radii[:6], [1.5, 1.2, 0.9, 0.6, 0.3, 0.0], atol=1e-12)
    # on the nest → m line throughout
    np.testing.assert_allclose(xy[:6, 0] * 0.9 - xy[:6, 1] * 1.2, 0.0, atol=1e-12)
    np.testing.assert_allclose(xy[6], m)  # reset to the manipulation point
    np.testing.assert_allclose(xy[7], (0.96, 0.72))


def test_anchor_last_step_is_min_delta_radius_and_r_nest_resets():
    s = LevySearch(LevyParams(), np.random.default_rng(0))
    s.start((0.5, 0.0), "missing", 0.1, theta=1.0)
    follow_anchor(s, int(4.5 / DT))
    xs = [a.x for a in s.anchors]
    # 0.5 → 0.2 → 0 (min(Δ, |i|) = 0.2) → reset to 0.5
    np.testing.assert_allclose(xs[:4], [0.5, 0.2, 0.0, 0.5], atol=1e-12)
    # an anchor already within r_nest resets at the first window's end
    s = LevySearch(LevyParams(), np.random.default_rng(0))
    s.start((0.08, 0.0), "missing", 0.1, theta=1.0)
    follow_anchor(s, int(1.5 / DT))
    assert [a.cause for a in s.anchors] == ["start", "reset"]


def test_theta_reach_reading_scales_the_anchor_step():
    s = LevySearch(LevyParams(theta_reading="reach"), np.random.default_rng(0))
    s.start((2.0, 0.0), "low_confidence", 0.1, theta=16.0)  # Δ_eff = 0.3·16/8 = 0.6
    follow_anchor(s, int(8.5 / DT))  # windows last reach_window = 8 s
    a = s.anchors
    assert len(a) == 2 and a[1].x == pytest.approx(1.4) and a[1].t == pytest.approx(8.0, abs=2 * DT)


def test_theta_range_reading_scales_the_tether_and_the_flights():
    for theta, radius in ((4.0, 0.3), (16.0, 1.2)):  # R_t·θ/8
        s = LevySearch(LevyParams(theta_reading="range", T_search_max=1e9),
                       np.random.default_rng(5))
        s.start((0.0, 0.0), "missing", 0.1, theta=theta)
        s.step((0.0, 0.0), dt=DT)
        lengths = []
        for _ in range(400):
            s.step((0.0, 0.0), dt=DT, avoiding=True)
            s.step((0.0, 0.0), dt=DT)
            lengths.append(s.flight["length"])
        assert max(lengths) <= 1.5 * theta / 8.0 and max(lengths) > 0.5 * 1.5 * theta / 8.0
        for _ in range(50):  # just beyond the scaled tether: the bearing back is enforced
            s.step((radius + 0.05, 0.0), dt=DT, avoiding=True)
            s.step((radius + 0.05, 0.0), dt=DT)
            d = (s.flight["direction"] - math.pi + math.pi) % (2 * math.pi) - math.pi
            assert abs(d) <= math.radians(45) + 1e-12
    s = LevySearch(LevyParams(theta_reading="range"), np.random.default_rng(0))
    s.start((2.0, 0.0), "missing", 0.1, theta=16.0)
    follow_anchor(s, int(8.5 / DT))  # windows last reach_window; the anchor steps Δ
    assert s.anchors[1].x == pytest.approx(1.7) and s.anchors[1].t == pytest.approx(8.0, abs=2 * DT)


# --------------------------------------------------------------------------- con and ending


def test_ends_only_when_con_exceeds_eps():
    s = LevySearch(LevyParams(), np.random.default_rng(0))
    assert s.start((1.0, 0.0), "low_confidence", 0.2)
    pos = (1.0, 0.0)
    cmd = s.step(pos, confidence=[1.0], dt=DT)
    assert s.con == pytest.approx(0.6) and s.active and cmd.phase == "walk"  # = ε: continue
    cmd = s.step(pos, confidence=0.3, dt=DT)  # scalar accepted
    assert s.con == pytest.approx(0.5) and s.active
    cmd = s.step(pos, confidence=[1.0, 1.0], dt=DT)  # (0.2+1+0.3+1+1)/5 = 0.7
    assert cmd.phase == "done" and cmd.ended == "confident" and not s.active
    assert cmd.con == pytest.approx(0.7) and s.last_ended == "confident"
    assert s.step(pos, dt=DT).phase == "idle"


def test_con_distinct_mode_counts_identities_once():
    s = LevySearch(LevyParams(con_mode="distinct"), np.random.default_rng(0))
    s.start((1.0, 0.0), "low_confidence", 0.2, landmark="M1")
    s.step((1.0, 0.0), confidence=[0.9, 0.9], ids=["L1", "L1"], dt=DT)
    assert s.con == pytest.approx(0.55)  # mean(0.2, 0.9), not mean(0.2, 0.9, 0.9)
    s.step((1.0, 0.0), confidence=[0.5], ids=["M1"], dt=DT)  # M1's newest r replaces 0.2
    assert s.con == pytest.approx(0.7)  # mean(0.5, 0.9) > ε
    assert not s.active and s.last_ended == "confident"
    # every event is kept, oldest (the seed r*) first; only con counts identities once
    assert s.events == [("M1", 0.2), ("L1", 0.9), ("L1", 0.9), ("M1", 0.5)]


def test_events_without_identities_are_anonymous_and_end_with_the_next_start():
    s = LevySearch(LevyParams(), np.random.default_rng(0))
    s.start((1.0, 0.0), "low_confidence", 0.2)
    s.step((1.0, 0.0), confidence=[0.3, 0.4], dt=DT)
    assert s.events == [(("#", 0), 0.2), (("#", 1), 0.3), (("#", 2), 0.4)]
    s.stop()
    assert len(s.events) == 3  # the last search's, until the next one starts
    s.start((1.0, 0.0), "missing", 0.1, landmark="L2")
    assert s.events == [("L2", 0.1)]


def test_no_con_updates_in_transit():
    s = LevySearch(LevyParams(), np.random.default_rng(0))
    s.start((1.0, 0.0), "low_confidence", 0.2, theta=1.0)
    pinned(s, (1.0, 0.0), int(1.2 / DT))  # first window over; the anchor moved to 0.7
    assert s.phase == "transit"
    cmd = s.step((1.0, 0.0), confidence=[1.0, 1.0, 1.0], dt=DT)
    assert cmd.phase == "transit" and s.con == pytest.approx(0.2)
    # the transit target is the anchor, relative to the robot
    np.testing.assert_allclose(cmd.target, (-0.3, 0.0), atol=1e-12)


def test_odour_preempts_at_any_time():
    for ticks in (0, 5, int(2.5 / DT)):
        s = LevySearch(LevyParams(), np.random.default_rng(0))
        s.start((1.0, 0.0), "missing", 0.1, theta=1.0)
        pinned(s, (1.0, 0.0), ticks)
        cmd = s.step((1.0, 0.0), odour_detected=True, dt=DT)
        assert cmd.ended == "odour" and not s.active
        np.testing.assert_array_equal(cmd.target, 0.0)


def test_search_max_time_aborts():
    s = LevySearch(LevyParams(T_search_max=10.0), np.random.default_rng(0))
    s.start((1.0, 0.0), "missing", 0.1)
    _, cmds = unicycle(s, (1.0, 0.0), 0.0, int(11 / DT))
    assert cmds[-1].ended == "timeout"
    assert len(cmds) == pytest.approx(10 / DT, abs=2)


def test_no_search_after_a_timeout_in_the_same_run():
    s = LevySearch(LevyParams(T_search_max=1.0), np.random.default_rng(0))
    s.start((1.0, 0.0), "missing", 0.1)
    unicycle(s, (1.0, 0.0), 0.0, int(1.5 / DT))
    assert s.last_ended == "timeout" and s.timed_out == 1
    assert not s.start((1.0, 0.0), "missing", 0.1)  # the run falls back on vector and odour
    s.new_run()
    assert s.start((1.0, 0.0), "missing", 0.1)
    lifted = LevySearch(LevyParams(T_search_max=1.0, max_timeouts_per_run=None),
                        np.random.default_rng(0))
    lifted.start((1.0, 0.0), "missing", 0.1)
    unicycle(lifted, (1.0, 0.0), 0.0, int(1.5 / DT))
    assert lifted.start((1.0, 0.0), "missing", 0.1)


def test_start_above_eps_ends_at_once():
    s = LevySearch(LevyParams(), np.random.default_rng(0))
    assert s.start((0.5, 0.0), "missing", 0.9)
    assert s.step((0.5, 0.0), dt=DT).ended == "confident"


# --------------------------------------------------------------------------- F5 and nesting


def test_f5_one_low_confidence_search_per_run():
    s = LevySearch(LevyParams(), np.random.default_rng(0))
    assert s.start((1.0, 0.0), "low_confidence", 0.2)
    assert not s.start((1.0, 0.0), "missing", 0.1)  # no nested search
    s.step((1.0, 0.0), confidence=[1.0, 1.0], dt=DT)
    assert not s.active
    assert not s.start((1.0, 0.0), "low_confidence", 0.2)  # F5
    assert s.start((1.0, 0.0), "missing", 0.1)  # missing searches are not limited here
    s.stop()
    assert s.start((1.0, 0.0), "missing", 0.1)
    s.new_run()
    assert not s.active
    assert s.start((1.0, 0.0), "low_confidence", 0.2)


def test_low_confidence_window_cap_option():
    s = LevySearch(LevyParams(lc_max_windows=3), np.random.default_rng(0))
    s.start((1.0, 0.0), "low_confidence", 0.25, theta=1.0)
    cmd = follow_anchor(s, int(10 / DT))
    assert cmd is not None and cmd.ended == "window_cap"
    assert len(s.anchors) == 3  # start + two propagations; the third window's end stops it


# --------------------------------------------------------------------------- transit timeout


def test_unreachable_anchor_times_out():
    s = LevySearch(LevyParams(), np.random.default_rng(0))
    s.start((1.0, 0.0), "missing", 0.1, theta=1.0)
    # the robot is stuck at m: the first window runs there, then transit to (0.7, 0) never ends
    cmds = pinned(s, (1.0, 0.0), int(7.5 / DT))
    a = s.anchors
    assert [e.cause for e in a] == ["start", "propagate", "unreachable"]
    # timeout = max(5 s, 2·0.3 m / 0.15 m/s = 4 s) = 5 s after the window ended
    assert a[2].t - a[1].t == pytest.approx(5.0, abs=2 * DT)
    assert (a[2].x, a[2].y) == pytest.approx((0.4, 0.0))
    # every tick after the first window is a transit (the abandoned anchor gets no window)
    assert [c.phase for c in cmds].count("walk") == pytest.approx(1.0 / DT, abs=2)
    assert all(c.phase == "transit" for c in cmds[int(1.1 / DT):])
    # the next transit, 0.6 m, gets proportionally longer: 2·0.6/0.15 = 8 s
    pinned(s, (1.0, 0.0), int(8.5 / DT))
    a = s.anchors
    assert [e.cause for e in a[2:]] == ["unreachable", "unreachable"]
    assert a[3].t - a[2].t == pytest.approx(2 * 0.6 / 0.15, abs=2 * DT)


def test_reachable_anchor_is_reached_by_transit():
    s = LevySearch(LevyParams(), np.random.default_rng(5))
    s.start((1.5, 0.0), "missing", 0.1, theta=2.0)
    poses, cmds = unicycle(s, (1.5, 0.0), 0.0, int(40 / DT))
    causes = [e.cause for e in s.anchors]
    assert "unreachable" not in causes and causes.count("propagate") >= 4
    phases = [c.phase for c in cmds]
    assert "transit" in phases and "walk" in phases


# --------------------------------------------------------------------------- the walk


def test_walk_is_tethered_to_the_anchor():
    # anchor at the nest, one endless window: 300 s of walking around one anchor
    s2 = LevySearch(LevyParams(T_search_max=1e9), np.random.default_rng(11))
    s2.start((0.0, 0.0), "missing", 0.1, theta=1e9)
    poses, cmds = unicycle(s2, (0.0, 0.0), 0.0, int(300 / DT))
    r = np.hypot(poses[:, 0], poses[:, 1])
    assert r.max() < 0.6 + 1.5 + 0.1  # R_t plus one flight
    assert np.median(r) < 0.6
    assert all(c.phase == "walk" for c in cmds)


def test_tether_direction_within_45_deg():
    s = LevySearch(LevyParams(T_search_max=1e9), np.random.default_rng(3))
    s.start((0.0, 0.0), "missing", 0.1, theta=1e9)
    s.step((0.0, 0.0), dt=DT)  # the window starts at the anchor
    # an AVOID tick truncates the flight, so the next tick draws a new one where the robot is
    for _ in range(200):
        s.step((1.0, 1.0), dt=DT, avoiding=True)
        s.step((1.0, 1.0), dt=DT)  # beyond R_t: bearing to i is −135°
        d = (s.flight["direction"] - math.radians(-135) + math.pi) % (2 * math.pi) - math.pi
        assert abs(d) <= math.radians(45) + 1e-12
    dirs = []
    for _ in range(2000):
        s.step((0.1, 0.0), dt=DT, avoiding=True)
        s.step((0.1, 0.0), dt=DT)  # inside R_t: uniform on [0, 2π)
        dirs.append(s.flight["direction"])
    assert stats.kstest(np.array(dirs) / (2 * math.pi), "uniform").pvalue > 0.01


def test_flights_are_redrawn_at_their_length():
    s = LevySearch(LevyParams(T_search_max=1e9), np.random.default_rng(8))
    s.start((0.0, 0.0), "missing", 0.1, theta=1e9)
    lengths = set()
    pos = np.zeros(2)
    for _ in range(3000):
        s.step(pos, dt=DT)
        f = s.flight
        lengths.add(f["length"])
        # teleport along the flight: each flight ends when l from its start
        u = np.array([math.cos(f["direction"]), math.sin(f["direction"])])
        pos = np.asarray(f["start"]) + min(np.linalg.norm(pos - f["start"]) + 0.1,
                                           f["length"]) * u
    x = np.array(sorted(lengths))
    assert len(x) > 300 and x.min() >= 0.05 and x.max() <= 1.5


def test_avoid_truncates_the_flight():
    s = LevySearch(LevyParams(), np.random.default_rng(0))
    s.start((0.0, 0.0), "missing", 0.1)
    s.step((0.0, 0.0), dt=DT)
    first = s.flight
    s.step((0.01, 0.0), dt=DT, avoiding=True)
    assert s.flight is None
    s.step((0.02, 0.0), dt=DT)
    assert s.flight is not None and s.flight["direction"] != first["direction"]
    assert s.flight["start"] == (0.02, 0.0)


def test_loop_mode_goes_out_half_and_returns_to_the_anchor():
    s = LevySearch(LevyParams(levy_mode="loop", T_search_max=1e9), np.random.default_rng(2))
    s.start((0.5, 0.5), "missing", 0.1, theta=1e9)
    poses, cmds = unicycle(s, (0.5, 0.5), 0.0, 1)
    f = s.flight
    assert f["leg"] == "out" and f["start"] == (0.5, 0.5)
    assert math.dist(f["target"], (0.5, 0.5)) == pytest.approx(f["length"] / 2)
    # arriving at the out point turns the excursion back to the anchor
    s.step(f["target"], dt=DT)
    g = s.flight
    assert g["leg"] == "back" and g["target"] == (0.5, 0.5) and g["length"] == f["length"]
    s.step((0.5, 0.5), dt=DT)
    assert s.flight["leg"] == "out" and s.flight["length"] != f["length"]
    # driven for a while, the loops stay within l_max/2 (+ turning slack) of the anchor
    poses, _ = unicycle(s, (0.5, 0.5), 0.0, int(120 / DT))
    assert np.hypot(poses[:, 0] - 0.5, poses[:, 1] - 0.5).max() < 0.75 + 0.1


def test_command_carries_the_flight_target_and_anchor():
    s = LevySearch(LevyParams(), np.random.default_rng(0))
    s.start((0.0, 0.0), "missing", 0.1)
    cmd = s.step((0.02, -0.01), dt=DT)  # within arrive_tol: the window starts at once
    assert cmd.phase == "walk" and cmd.ended is None
    np.testing.assert_allclose(cmd.target, np.subtract(s.flight["target"], (0.02, -0.01)),
                               atol=1e-15)
    assert cmd.anchor.tolist() == [0.0, 0.0] and cmd.con == pytest.approx(0.1)


# --------------------------------------------------------------------------- determinism


def test_same_seed_same_flights():
    runs = []
    for _ in range(2):
        s = LevySearch(LevyParams(), np.random.default_rng(42))
        s.start((1.2, 0.4), "missing", 0.1)
        poses, _ = unicycle(s, (1.2, 0.4), 1.0, int(60 / DT))
        runs.append((poses, s.anchors))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1]
    s = LevySearch(LevyParams(), np.random.default_rng(43))
    s.start((1.2, 0.4), "missing", 0.1)
    poses, _ = unicycle(s, (1.2, 0.4), 1.0, int(60 / DT))
    assert not np.array_equal(poses, runs[0][0])


def test_state_round_trip_continues_identically():
    s = LevySearch(LevyParams(levy_mode="loop"), np.random.default_rng(9))
    s.start((1.0, 0.5), "low_confidence", 0.1, landmark="M1")
    poses, _ = unicycle(s, (1.0, 0.5), 0.2, 500)
    x, y, h = poses[-1]
    snap = pickle.loads(pickle.dumps(s.state()))
    clone = LevySearch.from_state(snap)
    other = LevySearch(LevyParams(levy_mode="loop"), np.random.default_rng(0))
    other.load_state(snap)
    a, _ = unicycle(s, (x, y), h, 900)
    b, _ = unicycle(clone, (x, y), h, 900)
    c, _ = unicycle(other, (x, y), h, 900)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)
    assert s.anchors == clone.anchors and s.lc_started == clone.lc_started == 1
    # the snapshot was not aliased by the live objects' progress: it still continues the same
    d, _ = unicycle(LevySearch.from_state(snap), (x, y), h, 900)
    np.testing.assert_array_equal(a, d)


def test_load_state_keeps_the_receivers_parameters():
    # a checkpoint continued with other search parameters (experiment (b) branches one
    # checkpoint into several θ): the snapshot's fields and stream, the receiver's params
    s = LevySearch(LevyParams(), np.random.default_rng(5))
    s.start((1.0, 0.5), "missing", 0.1)
    unicycle(s, (1.0, 0.5), 0.2, 100)
    s.new_run()  # between runs, as at an episode-boundary checkpoint
    snap = s.state()
    branch = LevySearch(LevyParams(theta_fixed=4.0, theta_reading="reach"),
                        np.random.default_rng(0))
    branch.load_state(snap)
    assert branch.params.theta_fixed == 4.0 and branch.params.theta_reading == "reach"
    assert branch.rng.bit_generator.state == s.rng.bit_generator.state
    assert branch.searches == 1
    assert branch.start((1.0, 0.5), "missing", 0.1) and branch.theta == 4.0
    # from_state rebuilds with the saved parameters
    assert LevySearch.from_state(snap).params == s.params


# --------------------------------------------------------------------------- properties


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(-2.5, 2.5), y=st.floats(-2.5, 2.5),
    delta=st.floats(0.05, 1.0), r_nest=st.floats(0.0, 0.3),
)
def test_anchor_rule_property(x, y, delta, r_nest):
    s = LevySearch(LevyParams(Delta=delta, r_nest=r_nest), np.random.default_rng(0))
    s.start((x, y), "missing", 0.1, theta=1.0)
    follow_anchor(s, int(6.5 / DT))
    a = s.anchors
    assert len(a) >= 6
    for prev, cur in zip(a, a[1:], strict=False):
        rp = math.hypot(prev.x, prev.y)
        if rp <= r_nest:
            assert cur.cause == "reset" and (cur.x, cur.y) == (x, y)
        else:
            step = min(delta, rp)
            assert cur.cause == "propagate"
            assert math.hypot(cur.x, cur.y) == pytest.approx(rp - step, abs=1e-9)
            # straight towards the nest: no sideways component
            assert prev.x * cur.y - prev.y * cur.x == pytest.approx(0.0, abs=1e-9)
