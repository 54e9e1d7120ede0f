"""Arena layouts (explicit, A, C) and landmark manipulations (synthant.layouts)."""

import math

import numpy as np
import pytest
from pydantic import TypeAdapter, ValidationError
from synthant import layouts as Lm
from synthant.arena import ArenaParams

ADAPTER = TypeAdapter(Lm.LayoutParams)


def layout(spec, seed=0):
    return Lm.build_layout(ADAPTER.validate_python(spec), np.random.default_rng(seed))


def explicit(**kw):
    spec = {"kind": "explicit", "width": 3.0, "height": 3.0, "nest": [0.4, 0.5],
            "feeder": [2.5, 2.5],
            "landmarks": [{"name": f"L{i}", "position": [0.5 + 0.5 * i, 1.5]} for i in range(4)],
            "obstacles": [[[1.0, 2.2], [1.4, 2.2], [1.4, 2.4], [1.0, 2.4]]]}
    spec.update(kw)
    return layout(spec)


# --------------------------------------------------------------------------- layouts


def test_kind_defaults_to_arena_a_and_extra_keys_are_rejected():
    # pydantic equality: the same model class with the same field values
    assert ADAPTER.validate_python({}) == Lm.ArenaALayout()
    assert ADAPTER.validate_python({}).kind == "A"
    assert ADAPTER.validate_python({"width": 3.5}) == Lm.ArenaALayout(width=3.5)
    with pytest.raises(ValidationError):
        ADAPTER.validate_python({"kind": "A", "landmark_count": 3})
    with pytest.raises(ValidationError):
        ADAPTER.validate_python({"kind": "B"})


@pytest.mark.parametrize("seed", range(8))
def test_arena_a_constraints(seed):
    p = Lm.ArenaALayout()
    lay = Lm.arena_a(p, np.random.default_rng(seed))
    assert lay.names == [f"L{i}" for i in range(1, 11)]
    np.testing.assert_allclose(lay.feeder, [0.4 + 2.5 * math.cos(math.radians(35)),
                                            0.5 + 2.5 * math.sin(math.radians(35))])
    u = (lay.feeder - lay.nest) / 2.5
    n = np.array([-u[1], u[0]])
    rel = lay.positions - lay.nest
    along, off = rel @ u, rel @ n
    assert (along >= 0).all() and (along <= 2.5).all()  # alongside the route (§10.2)
    assert (np.abs(off) <= p.band).all()
    d = np.hypot(*(lay.positions[:, None] - lay.positions[None]).transpose(2, 0, 1))
    np.fill_diagonal(d, np.inf)
    assert d.min() >= p.min_separation
    assert np.hypot(*(lay.positions - lay.nest).T).min() >= p.min_goal_distance
    assert np.hypot(*(lay.positions - lay.feeder).T).min() >= p.min_goal_distance
    lo = p.landmark_radius + p.wall_clearance
    assert (lay.positions >= lo).all() and (lay.positions <= 3.0 - lo).all()
    # distinct default hues on hue-channel centres (15 deg), >= 30 deg apart, none exactly 0
    deg = np.rad2deg(lay.hues)
    np.testing.assert_allclose(deg, [15, 60, 90, 120, 165, 195, 240, 270, 300, 345])
    assert lay.hues.min() > 0


def test_arena_a_is_deterministic_per_seed():
    a = layout({"kind": "A"}, seed=3)
    b = layout({"kind": "A"}, seed=3)
    c = layout({"kind": "A"}, seed=4)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert not np.array_equal(a.positions, c.positions)


@pytest.mark.parametrize("seed", range(8))
def test_arena_c_constraints(seed):
    p = Lm.ArenaCLayout()
    lay = Lm.arena_c(p, np.random.default_rng(seed))
    assert lay.names == ["N1", "N2", "N3", "M1", "M2", "F1", "F2", "F3"]
    assert (lay.width, lay.height) == (3.0, 1.2)
    # three wall-attached 0.2 x 0.45 blocks alternating lower/upper, none cutting y = 0.6
    assert len(lay.obstacles) == 3
    for k, poly in enumerate(lay.obstacles):
        xs, ys = poly[:, 0], poly[:, 1]
        assert xs.max() - xs.min() == pytest.approx(0.2)
        assert ys.max() - ys.min() == pytest.approx(0.45)
        assert (ys.min() == 0.0) if k % 2 == 0 else (ys.max() == pytest.approx(1.2))
        assert ys.max() < 0.6 or ys.min() > 0.6
    pos = dict(zip(lay.names, lay.positions, strict=True))
    # middle pair 0.18 m off the line, away from the middle (upper) block
    np.testing.assert_allclose(pos["M1"], [1.4, 0.42])
    np.testing.assert_allclose(pos["M2"], [1.6, 0.42])
    for name in ("N1", "N2", "N3"):
        assert 2.2 <= pos[name][0] <= 2.6
    for name in ("F1", "F2", "F3"):
        assert 0.4 <= pos[name][0] <= 0.8
    for name in ("N1", "N2", "N3", "F1", "F2", "F3"):
        q = pos[name]
        assert p.line_clearance <= abs(q[1] - 0.6) <= p.band
        for o in lay.obstacles:
            assert Lm.point_polygon_distance(q, o) - p.landmark_radius >= p.obstacle_clearance
        assert min(math.dist(q, lay.nest), math.dist(q, lay.feeder)) >= p.min_goal_distance


def test_arena_c_middle_side_follows_the_blocks():
    lay = layout({"kind": "C", "first_obstacle_side": "upper"})
    pos = dict(zip(lay.names, lay.positions, strict=True))
    np.testing.assert_allclose(pos["M1"], [1.4, 0.78])


def test_explicit_layout_as_written():
    lay = explicit(landmarks=[{"name": "A", "position": [1.0, 1.0], "hue_deg": 90},
                              {"name": "B", "position": [2.0, 1.0]}])
    assert lay.names == ["A", "B"]
    np.testing.assert_allclose(lay.positions, [[1.0, 1.0], [2.0, 1.0]])
    np.testing.assert_allclose(lay.hues, [math.pi / 2, 1.5 * math.pi])  # B: default for 2
    assert len(lay.obstacles) == 1


@pytest.mark.parametrize("bad", [
    {"landmarks": [{"name": "A", "position": [1, 1]}, {"name": "A", "position": [2, 1]}]},
    {"obstacles": [[[0, 0], [1, 1], [1, 0], [0, 1]]]},  # self-intersecting
    {"obstacles": [[[0, 0], [1, 1]]]},
    {"obstacles": [[[2.9, 1.0], [3.1, 1.0], [3.1, 1.2]]]},  # through the wall
    {"landmarks": [{"name": "A", "position": [0.02, 1.0]}]},  # into the wall
    {"feeder": [3.5, 1.0]},
])
def test_explicit_layout_validation(bad):
    with pytest.raises(ValidationError):
        explicit(**bad)


def test_geometry_helpers():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    assert Lm.is_convex(sq) and Lm.is_convex(sq[::-1])
    assert Lm.point_polygon_distance((0.5, 0.5), sq) == 0.0
    assert Lm.point_polygon_distance((2.0, 0.5), sq) == pytest.approx(1.0)
    assert Lm.point_polygon_distance((2.0, 2.0), sq) == pytest.approx(math.sqrt(2))


# --------------------------------------------------------------------------- manipulations


def manip(**kw):
    return Lm.Manipulation(**kw)


def test_manipulation_timing():
    assert manip(run=22, remove=["M1"]).applies(21)
    assert not manip(run=22, remove=["M1"]).applies(22)
    assert manip(episode=3, remove=["M1"]).applies(3)
    m = manip(from_run=11, until_run=13, displace=["L1"])
    assert [m.applies(e) for e in range(9, 14)] == [False, True, True, True, False]
    assert manip(from_episode=2, displace=["L1"]).applies(100)


@pytest.mark.parametrize("bad", [
    {"remove": ["L1"]},  # no timing
    {"run": 1, "episode": 0, "remove": ["L1"]},
    {"run": 1, "until_run": 3, "remove": ["L1"]},
    {"run": 1},  # no action
    {"run": 0, "remove": ["L1"]},  # runs count from 1
    {"run": 1, "remove": ["L1"], "typo": 1},
])
def test_manipulation_validation(bad):
    with pytest.raises(ValidationError):
        manip(**bad)


def test_unknown_landmark_names_are_config_errors():
    with pytest.raises(ValidationError, match="unknown landmark"):
        ArenaParams(arena={"kind": "C"}, manipulations=[{"run": 2, "remove": ["L1"]}])
    with pytest.raises(ValidationError, match="outside"):
        ArenaParams(manipulations=[{"run": 2, "move": {"L1": [4.0, 1.0]}}])


def test_remove_move_restore():
    lay = explicit()
    st = Lm.LandmarkState.from_layout(lay)
    ms = [manip(run=2, remove=["L1", "L2"]), manip(run=3, move={"L3": [2.0, 2.0]}),
          manip(run=4, restore=["L1", "L2", "L3"])]
    rng = np.random.default_rng(0)
    assert Lm.apply_manipulations(ms, 0, lay, st, rng) == []
    ev = Lm.apply_manipulations(ms, 1, lay, st, rng)
    assert [(e["landmark"], e["action"], e["position"]) for e in ev] == [
        ("L1", "remove", None), ("L2", "remove", None)]
    assert ev[0]["previous"] == [1.0, 1.5]
    obs = st.observed()
    assert np.isnan(obs[1:3]).all() and not np.isnan(obs[[0, 3]]).any()
    ev = Lm.apply_manipulations(ms, 2, lay, st, rng)
    assert ev == [{"landmark": "L3", "action": "move", "previous": [2.0, 1.5],
                   "position": [2.0, 2.0]}]
    assert np.isnan(st.observed()[1:3]).all()  # removals persist
    ev = Lm.apply_manipulations(ms, 3, lay, st, rng)
    assert [e["previous"] for e in ev] == [None, None, [2.0, 2.0]]
    np.testing.assert_array_equal(st.observed(), lay.positions)


@pytest.mark.parametrize("seed", range(5))
def test_displacement_respects_min_shift_and_clearance(seed):
    lay = layout({"kind": "C"}, seed=seed)
    st = Lm.LandmarkState.from_layout(lay)
    names = ["N1", "N2", "N3", "F1", "F2", "F3"]
    m = manip(from_run=2, displace=names, min_shift=0.5, clearance=0.2)
    rng = np.random.default_rng(seed)
    for episode in range(1, 6):
        before = st.positions.copy()
        ev = Lm.apply_manipulations([m], episode, lay, st, rng)
        assert [e["landmark"] for e in ev] == names
        for name in names:
            j = lay.names.index(name)
            assert math.dist(st.positions[j], before[j]) >= 0.5
            others = np.delete(st.positions, j, axis=0)
            gap = Lm.clearance_gap(lay, st.positions[j], lay.radii[j], others,
                                   np.delete(lay.radii, j))
            assert gap >= 0.2
        # the middle pair never moves
        np.testing.assert_array_equal(st.positions[3:5], lay.positions[3:5])


def test_displacement_same_seed_same_draws_and_skips_removed():
    lay = explicit()
    ms = [manip(run=1, remove=["L1"]), manip(from_run=1, displace=["L1", "L2", "L3"],
                                             min_shift=0.3, clearance=0.1)]
    out = []
    for _ in range(2):
        st = Lm.LandmarkState.from_layout(lay)
        ev = Lm.apply_manipulations(ms, 0, lay, st, np.random.default_rng(7))
        out.append(st.positions.copy())
        assert [e["landmark"] for e in ev] == ["L1", "L2", "L3"]  # L1 removed, not displaced
    np.testing.assert_array_equal(out[0], out[1])
    np.testing.assert_array_equal(out[0][0], lay.positions[0])


def test_impossible_displacement_fails_clearly():
    lay = explicit()
    st = Lm.LandmarkState.from_layout(lay)
    m = manip(run=1, displace=["L1"], min_shift=10.0, max_tries=50)
    with pytest.raises(RuntimeError, match="could not place landmark L1"):
        Lm.apply_manipulations([m], 0, lay, st, np.random.default_rng(0))
