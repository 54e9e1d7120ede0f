"""The synthant.arena module stepped directly with hand-made motor inputs."""

import json
import math
import pickle

import numpy as np
import pymunk
import pytest
from synthant import sensors as S
from synthant.arena import Arena, ArenaParams
from synthant.popcode import decode_angle
from synthant.replay import EXAMPLE_TRACK, load_track
from synthant.world import CAT_LANDMARK, CAT_OBSTACLE, CAT_WALL

from neurosim.errors import ConfigError
from neurosim.modules import ModuleContext
from neurosim.types.registry import MODULES

DT = 1 / 30
QUIET = {"motor": {"speed_noise": 0.0, "omega_noise": 0.0}, "compass": {"noise_deg": 0.0},
         "odometry": {"noise": 0.0}, "odour": {"noise": 0.0}, "camera": {"hue_noise_deg": 0.0}}
EMPTY = {"kind": "explicit", "width": 3.0, "height": 3.0, "nest": [0.4, 0.5],
         "feeder": [2.5, 2.5]}
FWD, BACK, LEFT, RIGHT, STOP = ([1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1.0],
                                [0.0, 0, 0, 0])


def make(seed=0, quiet=True, episode=0, **params):
    if quiet:
        params = {**QUIET, **params}
    ctx = ModuleContext(name="arena", dt=DT, rng=np.random.default_rng(seed), seed=seed)
    m = Arena(ArenaParams(**params), ctx)
    outs = {k: np.zeros(p.size) for k, p in m.outputs.items()}
    m.init(outs)
    if episode is not None:
        m.on_episode_start(episode)
    return m, outs, ctx


def run(m, outs, motor, n):
    poses = []
    for _ in range(n):
        m.step({"motor": np.asarray(motor, dtype=float)}, outs)
        poses.append(m.pose.copy())
    return np.array(poses)


def test_registered_under_its_name():
    import synthant

    synthant.register()
    synthant.register()  # idempotent
    assert MODULES.get("synthant.arena") is Arena
    assert Arena.type_name == "synthant.arena"


def test_defaults_are_the_spec_values():
    p = ArenaParams()
    assert (p.robot.radius, p.motor.v_max, p.motor.omega_max) == (0.035, 0.15, 2.0)
    assert (p.motor.speed_noise, p.motor.omega_noise, p.compass.noise_deg) == (0.05, 0.05, 2.0)
    assert (len(p.proximity.angles_deg), p.proximity.range) == (8, 0.10)
    assert (p.camera.pixels, p.camera.fov_deg, p.odour.sigma, p.odour.noise) == (180, 360, 0.25,
                                                                                 0.01)
    assert p.arena.kind == "A"
    with pytest.raises(ValueError):
        ArenaParams(camera={"pixel": 90})


def test_documented_yaml_example_validates():
    import yaml
    from synthant import arena

    block = arena.__doc__.split("§10)::")[1].split("Random streams")[0]
    p = ArenaParams(**yaml.safe_load(block))
    assert p.arena.kind == "C" and p.arena.seed == 7 and len(p.manipulations) == 2


def test_port_sizes_come_from_params():
    m, outs, _ = make(camera={"pixels": 90, "colour_sectors": 18, "colour_channels": 12},
                      proximity={"angles_deg": [0, 90, 180, 270]}, compass={"cells": 6})
    sizes = {k: p.size for k, p in m.outputs.items()}
    assert sizes == {"proximity": 4, "camera_landmark": 90, "camera_hue": 90,
                     "camera_occupancy": 90, "compass": 6, "odometry": 2, "odometry_code": 6,
                     "odour": 2, "contact": 2, "camera_colour": 18 * 12}
    assert m.inputs["motor"].size == 4
    run(m, outs, FWD, 2)  # steps fine with the custom sizes


# --------------------------------------------------------------------------- driving


def test_straight_driving_advances_v_dt_per_tick():
    m, outs, _ = make(arena=EMPTY, start={"position": [1.0, 1.5], "heading_deg": 0.0})
    poses = run(m, outs, FWD, 60)
    # the command acts after one of the 4 substeps (motor latency), then exactly v dt per tick
    first = 0.15 * DT * 3 / 4
    np.testing.assert_allclose(poses[0, 0], 1.0 + first, atol=1e-12)
    np.testing.assert_allclose(np.diff(poses[:, 0]), 0.15 * DT, atol=1e-12)
    np.testing.assert_allclose(poses[:, 0], 1.0 + first + 0.15 * DT * np.arange(60), atol=1e-10)
    np.testing.assert_allclose(poses[:, 1:], [[1.5, 0.0]] * 60, atol=1e-12)
    assert outs["odometry"][0] == pytest.approx(0.15 * DT, abs=1e-12)
    assert outs["odometry"][1] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(outs["odometry_code"], 0.15 * DT * outs["compass"])


def test_half_rates_and_reversing():
    m, outs, _ = make(arena=EMPTY, start={"position": [1.0, 1.5], "heading_deg": 90.0})
    poses = run(m, outs, [0.5, 0, 0, 0], 10)
    np.testing.assert_allclose(np.diff(poses[:, 1]), 0.075 * DT, atol=1e-12)
    y = m.pose[1]
    poses = run(m, outs, BACK, 10)
    # first tick: one substep still at +0.075 m/s, three at -0.15 m/s
    assert poses[0, 1] - y == pytest.approx((0.075 / 4 - 0.15 * 3 / 4) * DT, abs=1e-12)
    np.testing.assert_allclose(np.diff(poses[:, 1]), -0.15 * DT, atol=1e-12)
    assert outs["odometry"][0] == pytest.approx(-0.15 * DT, abs=1e-12)
    # rates are clipped to [0, 1]
    poses = run(m, outs, [3.0, -1.0, 0, 0], 5)
    np.testing.assert_allclose(np.diff(poses[1:, 1]), 0.15 * DT, atol=1e-12)


def test_turning_in_place():
    m, outs, _ = make(arena=EMPTY, start={"position": [1.0, 1.5], "heading_deg": 0.0})
    poses = run(m, outs, LEFT, 30)
    # 2 rad/s from the second substep on
    np.testing.assert_allclose(poses[:, 2], 2.0 * DT * (np.arange(1, 31) - 0.25), atol=1e-10)
    np.testing.assert_allclose(poses[:, :2], [[1.0, 1.5]] * 30, atol=1e-12)
    assert outs["odometry"][0] == pytest.approx(0.0, abs=1e-12)
    assert outs["odometry"][1] == pytest.approx(2.0 - 0.5 * DT, abs=1e-10)
    poses = run(m, outs, RIGHT, 30)
    # one substep of latency at each switch: +2 rad/s * dt/4 is left over
    assert poses[-1, 2] == pytest.approx(0.5 * DT, abs=1e-10)
    # forward + left: a circle of radius v / omega (chords of it, one per tick)
    poses = run(m, outs, [1.0, 0, 1.0, 0], 96)[2:, :2]  # ~ one full turn (2 pi / 2 / dt)
    A = np.column_stack([poses, np.ones(len(poses))])
    (cx, cy, c), *_ = np.linalg.lstsq(A, (poses**2).sum(1), rcond=None)
    radius = math.sqrt(c + cx**2 / 4 + cy**2 / 4)
    assert radius == pytest.approx(0.075, rel=1e-3)
    np.testing.assert_allclose(np.hypot(poses[:, 0] - cx / 2, poses[:, 1] - cy / 2), radius,
                               atol=1e-6)


def test_wall_stops_the_robot_without_tunnelling():
    m, outs, _ = make(arena=EMPTY, start={"position": [2.8, 1.5], "heading_deg": 0.0})
    poses = run(m, outs, FWD, 120)
    limit = 3.0 - 0.035
    assert poses[:, 0].max() <= limit + 1e-3
    assert poses[-1, 0] == pytest.approx(limit, abs=1e-3)
    np.testing.assert_allclose(poses[-30:, 0], poses[-1, 0], atol=1e-4)  # stopped
    assert outs["odometry"][0] == pytest.approx(0.0, abs=1e-4)
    assert outs["proximity"][0] == pytest.approx(1.0, abs=0.02)  # touching
    assert outs["proximity"][4] == 0.0  # nothing behind


def test_no_tunnelling_at_high_speed():
    # 3 m/s = 10 cm per tick, more than a landmark's diameter
    arena = {**EMPTY, "landmarks": [{"name": "L1", "position": [2.0, 1.5]}]}
    m, outs, _ = make(arena=arena, motor={**QUIET["motor"], "v_max": 3.0},
                      start={"position": [1.0, 1.5], "heading_deg": 0.0})
    poses = run(m, outs, FWD, 60)
    # an impact overlaps by at most one substep (2.5 cm at this speed), then contact pushes
    # the robot out: it never passes the landmark and comes to rest in front of it
    assert poses[:, 0].max() < 2.0 - 0.075 + 0.025
    assert poses[-1, 0] == pytest.approx(2.0 - 0.075, abs=1e-3)
    m, outs, _ = make(arena=EMPTY, motor={**QUIET["motor"], "v_max": 3.0},
                      start={"position": [1.0, 1.5], "heading_deg": 0.0})
    poses = run(m, outs, FWD, 60)
    assert poses[:, 0].max() < 3.0 - 0.035 + 0.025
    assert poses[-1, 0] == pytest.approx(3.0 - 0.035, abs=1e-3)


def test_robot_slides_along_a_wall():
    m, outs, _ = make(arena=EMPTY, start={"position": [1.0, 2.9], "heading_deg": 45.0})
    poses = run(m, outs, FWD, 60)
    assert poses[:, 1].max() <= 3.0 - 0.035 + 1e-3
    # the component along the wall keeps going: 0.15 cos 45 m/s
    assert np.diff(poses[-20:, 0]).mean() == pytest.approx(0.15 * DT * math.cos(math.pi / 4),
                                                           rel=1e-2)
    # odometry: displacement projected on the heading
    assert outs["odometry"][0] == pytest.approx(0.15 * DT * 0.5, rel=1e-2)


# --------------------------------------------------------------------------- sensors in place


def test_proximity_reads_known_wall_distance():
    m, outs, _ = make(arena=EMPTY, start={"position": [2.9, 1.5], "heading_deg": 0.0})
    d = 3.0 - 2.9 - 0.035  # from the rim
    assert outs["proximity"][0] == pytest.approx(1.0 - d / 0.10)
    # rays at +-45 deg see the same wall at d / cos 45 from the centre's projection
    d45 = 0.1 / math.cos(math.pi / 4) - 0.035
    assert outs["proximity"][1] == pytest.approx(max(0.0, 1.0 - d45 / 0.10))
    assert outs["proximity"][2] == 0.0 and outs["proximity"][6] == 0.0


@pytest.mark.parametrize("seed", range(3))
def test_proximity_agrees_with_pymunk_segment_queries(seed, tmp_path):
    free, _, _ = make(arena={"kind": "C"}, seed=seed)
    rng = np.random.default_rng(seed)
    mask = pymunk.ShapeFilter(mask=CAT_WALL | CAT_LANDMARK | CAT_OBSTACLE)
    r, rng_ = 0.035, 0.10
    poses = []
    while len(poses) < 40:
        x, y, th = rng.uniform(0.05, 2.95), rng.uniform(0.05, 1.15), rng.uniform(-3, 3)
        if not free.world.space.point_query((x, y), r, mask):  # else the robot would overlap
            poses.append((x, y, th))
    # the replay puts the robot at one pose per tick; the same seed builds the same layout
    write_track(tmp_path / "poses.csv", [(k * DT, *p) for k, p in enumerate(poses)])
    m, outs, _ = make(arena={"kind": "C"}, seed=seed, replay=str(tmp_path / "poses.csv"),
                      end_on_goal=False)
    np.testing.assert_array_equal(m.layout.positions, free.layout.positions)
    angles = np.deg2rad(m.params.proximity.angles_deg)
    seen = 0
    for tick, pose in enumerate(poses):
        if tick:
            m.step({"motor": np.zeros(4)}, outs)
        x, y, th = (float(v) for v in m.pose)
        assert (x, y) == pytest.approx(pose[:2], abs=1e-9)
        for k, a in enumerate(angles):
            u = (math.cos(th + a), math.sin(th + a))
            start = (x + r * u[0], y + r * u[1])
            end = (x + (r + rng_) * u[0], y + (r + rng_) * u[1])
            hit = m.world.space.segment_query_first(start, end, 0.0, mask)
            expected = 0.0 if hit is None else 1.0 - hit.alpha
            assert outs["proximity"][k] == pytest.approx(expected, abs=1e-6)
        seen += bool(outs["proximity"].any())
    assert seen >= 5  # enough poses near a wall, landmark or obstacle to compare depths


def test_camera_sees_landmark_ahead_with_its_hue():
    arena = {**EMPTY, "landmarks": [{"name": "L1", "position": [1.5, 1.5], "hue_deg": 90.0}]}
    m, outs, _ = make(arena=arena, start={"position": [1.0, 1.5], "heading_deg": 0.0})
    np.testing.assert_array_equal(np.flatnonzero(outs["camera_landmark"]), [88, 89, 90, 91])
    np.testing.assert_allclose(outs["camera_hue"][88:92], 0.25)
    assert outs["camera_hue"].sum() == pytest.approx(1.0)
    np.testing.assert_array_equal(outs["camera_occupancy"], outs["camera_landmark"])
    run(m, outs, LEFT, 45)  # turn left by 90 deg: the landmark moves to the right half
    assert np.flatnonzero(outs["camera_landmark"]).max() < 90


def test_odour_and_contact_at_the_feeder():
    m, outs, _ = make(arena=EMPTY, start={"position": [2.5, 2.5], "heading_deg": 0.0},
                      end_on_goal=False)
    np.testing.assert_allclose(outs["odour"], math.exp(-(0.03**2) / (2 * 0.25**2)))
    np.testing.assert_array_equal(outs["contact"], [0.0, 1.0])
    m, outs, _ = make(arena=EMPTY)
    np.testing.assert_array_equal(outs["contact"], [1.0, 0.0])  # starts in the nest
    np.testing.assert_allclose(m.pose[:2], [0.4, 0.5])


def test_compass_noise_statistics():
    m, outs, _ = make(arena=EMPTY, quiet=True, compass={"noise_deg": 2.0},
                      start={"position": [1.0, 1.5], "heading_deg": 30.0})
    err = []
    for _ in range(4000):
        m.step({"motor": np.zeros(4)}, outs)
        err.append(S.wrap_angle(float(outs["odometry"][1]) - m.pose[2]))
        assert S.wrap_angle(decode_angle(outs["compass"]) -
                            outs["odometry"][1]) == pytest.approx(0.0, abs=1e-9)
    err = np.rad2deg(err)
    assert abs(err.mean()) < 0.15
    assert err.std() == pytest.approx(2.0, rel=0.05)


def test_motor_noise_statistics():
    m, outs, _ = make(arena=EMPTY, quiet=True, motor={"speed_noise": 0.05, "omega_noise": 0.0},
                      start={"position": [0.3, 1.5], "heading_deg": 0.0})
    steps = []
    for _ in range(300):
        m.step({"motor": np.array(FWD)}, outs)
        steps.append(outs["odometry"][0])
    ratio = np.array(steps[1:]) / (0.15 * DT)
    assert abs(ratio.mean() - 1.0) < 0.01
    # a tick's step mixes one substep of the previous tick's speed with three of its own:
    # sd = 0.05 sqrt(1 + 9) / 4
    assert ratio.std() == pytest.approx(0.05 * math.sqrt(10) / 4, rel=0.15)


# --------------------------------------------------------------------------- episodes


def test_feeder_contact_ends_the_episode_with_goal():
    arena = {**EMPTY, "feeder": [1.3, 1.5]}
    m, outs, ctx = make(arena=arena, start={"position": [1.0, 1.5], "heading_deg": 0.0})
    n = 0
    while ctx.outcome is None and n < 200:
        m.step({"motor": np.array(FWD)}, outs)
        n += 1
    assert ctx.outcome == "goal"
    # contact when the discs touch: 0.3 - 0.035 - 0.05 = 0.215 m at 5 mm per tick (the first
    # tick 3.75 mm: motor latency)
    assert n == math.ceil((0.215 + 0.25 * 0.15 * DT) / (0.15 * DT) - 1e-9)
    run(m, outs, FWD, 5)
    goals = [e for e in ctx.events if e[2] == "goal"]
    assert len(goals) == 1
    assert goals[0][3]["x"] == pytest.approx(1.0 + (n - 0.25) * 0.15 * DT)


def test_end_on_goal_false_only_reports():
    arena = {**EMPTY, "feeder": [1.1, 1.5]}
    m, outs, ctx = make(arena=arena, start={"position": [1.0, 1.5], "heading_deg": 0.0},
                        end_on_goal=False)
    run(m, outs, FWD, 5)
    assert ctx.outcome is None
    assert [e[2] for e in ctx.events] == ["goal"]


def test_manipulations_at_given_episodes():
    arena = {**EMPTY, "landmarks": [{"name": f"L{i}", "position": [1.5, 0.5 + 0.5 * i]}
                                    for i in range(1, 5)]}
    manips = [{"run": 2, "remove": ["L1"]}, {"episode": 2, "move": {"L2": [2.0, 2.8]}},
              {"run": 4, "restore": ["L1", "L2"]}]
    m, outs, ctx = make(arena=arena, manipulations=manips, episode=None,
                        start={"position": [1.0, 1.0], "heading_deg": 0.0})
    layout = m.layout.positions.copy()
    rows = []
    for ep in range(5):
        ctx.events.clear()
        m.on_episode_start(ep)
        kinds = [(e[2], e[3]["landmark"], e[3]["action"]) for e in ctx.events]
        landmark_shapes = [s for s in m.world.space.shapes
                           if s.filter.categories == CAT_LANDMARK]
        rows.append((kinds, len(landmark_shapes), outs["camera_landmark"][88:92].sum()))
        assert m.episode_recordables() == {"landmarks": (4, 2)}
        obs = m.on_episode_end(ep, "timeout")["landmarks"]
        if ep == 1:
            assert np.isnan(obs[0]).all()
            np.testing.assert_array_equal(obs[1:], layout[1:])
        if ep == 2:
            np.testing.assert_array_equal(obs[1], [2.0, 2.8])
        if ep in (3, 4):
            np.testing.assert_array_equal(obs, layout)
    assert [r[0] for r in rows] == [[], [("manipulation", "L1", "remove")],
                                    [("manipulation", "L2", "move")],
                                    [("manipulation", "L1", "restore"),
                                     ("manipulation", "L2", "restore")], []]
    assert [r[1] for r in rows] == [4, 3, 3, 4, 4]
    # L1 straight ahead of the start pose: seen unless removed
    assert rows[0][2] > 0 and rows[1][2] == 0 and rows[2][2] == 0 and rows[3][2] > 0
    payload = [e[3] for e in ctx.events]  # none in episode 4
    assert payload == []


def test_random_displacement_in_the_module():
    manips = [{"from_run": 2, "displace": [f"L{i}" for i in range(1, 10)],
               "min_shift": 0.5, "clearance": 0.2}]
    a, outs_a, ctx_a = make(seed=3, manipulations=manips)
    b, outs_b, _ = make(seed=3, manipulations=manips)
    c, _, _ = make(seed=4, manipulations=manips)
    np.testing.assert_array_equal(a.layout.positions, b.layout.positions)
    assert not np.array_equal(a.layout.positions, c.layout.positions)
    run(b, outs_b, FWD, 50)  # b runs episode 0 longer: the draws must not depend on it
    prev = a.layout.positions.copy()
    for ep in range(1, 5):
        a.on_episode_start(ep)
        b.on_episode_start(ep)
        np.testing.assert_array_equal(a.landmarks.positions, b.landmarks.positions)
        pos = a.landmarks.positions
        shift = np.hypot(*(pos - prev).T)
        assert (shift[:9] >= 0.5).all() and shift[9] == 0.0  # L10 never moves
        for j in range(10):
            others = np.delete(pos, j, axis=0)
            from synthant.layouts import clearance_gap
            if j < 9:
                assert clearance_gap(a.layout, pos[j], 0.04, others, np.full(9, 0.04)) >= 0.2
        prev = pos.copy()
    moves = [e for e in ctx_a.events if e[2] == "manipulation"]
    assert len(moves) == 4 * 9 and all(e[3]["action"] == "displace" for e in moves)


def test_start_heading_drawn_per_episode_or_given():
    a, _, _ = make(seed=1, arena=EMPTY)
    b, _, _ = make(seed=1, arena=EMPTY)
    assert a.pose[2] == b.pose[2]
    headings = []
    for ep in range(4):
        a.on_episode_start(ep)
        headings.append(a.pose[2])
        np.testing.assert_allclose(a.pose[:2], [0.4, 0.5])
    assert len(set(headings)) == 4
    c, _, _ = make(arena=EMPTY, start={"heading_deg": 90.0})
    assert c.pose[2] == pytest.approx(math.pi / 2)


def test_episode_start_resets_pose_and_world():
    m, outs, _ = make(arena=EMPTY, start={"heading_deg": 0.0})
    run(m, outs, [1.0, 0, 0.3, 0], 100)
    m.on_episode_start(1)
    np.testing.assert_allclose(m.pose, [0.4, 0.5, 0.0])
    assert m.world.body.velocity == (0.0, 0.0)
    poses = run(m, outs, FWD, 3)  # from rest again: the first tick has the latency
    np.testing.assert_allclose(poses[:, 0], 0.4 + 0.15 * DT * (np.arange(1, 4) - 0.25),
                               atol=1e-12)


# --------------------------------------------------------------------------- replay


def write_track(path, rows):
    with open(path, "w") as fh:
        fh.write("# a test track\nt,x,y,heading,extra\n")
        for r in rows:
            fh.write(",".join(f"{v}" for v in r) + ",0\n")


def test_replay_follows_the_csv(tmp_path, monkeypatch):
    # 2 s along x at 0.2 m/s while turning from 170 deg through 180 to -170 deg
    t = np.linspace(0.0, 2.0, 5)
    heading = np.deg2rad([170, 175, 180, -175, -170])
    write_track(tmp_path / "track.csv", zip(t, 0.5 + 0.2 * t, 1.0 + 0 * t, heading, strict=True))
    monkeypatch.chdir(tmp_path)
    m, outs, ctx = make(arena=EMPTY, replay="track.csv")  # relative to the cwd
    np.testing.assert_allclose(m.pose, [0.5, 1.0, math.radians(170)])
    poses = run(m, outs, BACK, 59)  # the motor port is ignored
    k = np.arange(1, 60)
    np.testing.assert_allclose(poses[:, 0], 0.5 + 0.2 * k * DT, atol=1e-12)
    np.testing.assert_allclose(poses[:, 1], 1.0)
    # headings interpolate through +-180 the short way: 170 + 10 deg/s
    np.testing.assert_allclose(S.wrap_angle(poses[:, 2] - np.deg2rad(170 + 10 * k * DT)), 0.0,
                               atol=1e-12)
    # perception along the track: odometry = track step projected on the heading
    # (mid-tick heading of the last tick: 170 + 10 * 58.5 / 30 deg)
    assert outs["odometry"][0] == pytest.approx(0.2 * DT * math.cos(math.radians(189.5)),
                                                rel=1e-9)
    poses = run(m, outs, FWD, 5)  # past the end: hold
    np.testing.assert_allclose(poses[-1], [0.9, 1.0, math.radians(-170)], atol=1e-12)
    assert ctx.outcome is None


def test_replay_end_can_end_the_episode(tmp_path):
    write_track(tmp_path / "t.csv", [(0, 1.0, 1.0, 0.0), (0.5, 1.05, 1.0, 0.0)])
    m, outs, ctx = make(arena=EMPTY, replay=str(tmp_path / "t.csv"), replay_end="end")
    run(m, outs, STOP, 14)
    assert ctx.outcome is None
    run(m, outs, STOP, 1)
    assert ctx.outcome == "track_end"


@pytest.mark.parametrize("content, match", [
    (None, "cannot read"), ("t,x,y\n0,1,1\n1,1,1\n", "lacks column"),
    ("t,x,y,heading\n0,1,1,0\n", "at least two"), ("t,x,y,heading\n0,1,1,0\n0,1,1,0\n",
                                                    "increase"),
    ("t,x,y,heading\n0,1,1,0\n1,a,1,0\n", ":3: expected numbers"),
])
def test_replay_errors_are_config_errors(tmp_path, content, match):
    p = tmp_path / "bad.csv"
    if content is not None:
        p.write_text(content)
    with pytest.raises(ConfigError, match=match):
        make(arena=EMPTY, replay=str(p))


def test_example_track_is_an_outbound_run_to_the_arena_a_feeder():
    track = load_track(EXAMPLE_TRACK)
    assert 200 <= len(track.t) <= 1000
    m, outs, ctx = make(replay=str(EXAMPLE_TRACK))
    np.testing.assert_allclose(m.pose[:2], m.layout.nest)
    n = 0
    while ctx.outcome is None and n < 2000:
        m.step({"motor": np.zeros(4)}, outs)
        n += 1
    assert ctx.outcome == "goal"
    assert n * DT == pytest.approx(track.duration, abs=0.5)


# --------------------------------------------------------------------------- determinism


def drive_randomly(m, outs, n, seed=9):
    rng = np.random.default_rng(seed)
    motors = np.repeat(rng.uniform(0, 1, (n // 20 + 1, 4)), 20, axis=0)[:n]
    poses, ports = [], []
    for u in motors:
        m.step({"motor": u}, outs)
        poses.append(m.pose.copy())
        ports.append(np.concatenate([outs[k] for k in sorted(outs)]))
    return np.array(poses), np.array(ports)


def test_same_seed_bit_identical():
    a, outs_a, _ = make(seed=5, quiet=False, arena={"kind": "C"})
    b, outs_b, _ = make(seed=5, quiet=False, arena={"kind": "C"})
    pa, oa = drive_randomly(a, outs_a, 400)
    pb, ob = drive_randomly(b, outs_b, 400)
    np.testing.assert_array_equal(pa, pb)
    np.testing.assert_array_equal(oa, ob)
    c, outs_c, _ = make(seed=6, quiet=False, arena={"kind": "C"})
    pc, _ = drive_randomly(c, outs_c, 400)
    assert not np.array_equal(pa, pc)


def test_checkpoint_round_trip_continues_bit_identically():
    a, outs_a, _ = make(seed=5, quiet=False, arena={"kind": "C"})
    drive_randomly(a, outs_a, 250, seed=1)  # includes wall and obstacle contacts
    state = pickle.loads(pickle.dumps(a.get_state()))
    expected = drive_randomly(a, outs_a, 300, seed=2)
    # a fresh instance with another seed, restored, continues exactly like the original
    b, outs_b, _ = make(seed=99, quiet=False, arena={"kind": "C"})
    b.set_state(state)
    got = drive_randomly(b, outs_b, 300, seed=2)
    np.testing.assert_array_equal(expected[0], got[0])
    np.testing.assert_array_equal(expected[1], got[1])
    # restoring in place rewinds the original too
    a.set_state(state)
    again = drive_randomly(a, outs_a, 300, seed=2)
    np.testing.assert_array_equal(expected[0], again[0])


def test_checkpoint_keeps_episode_streams():
    manips = [{"from_run": 2, "displace": ["L1"], "min_shift": 0.5}]
    a, outs_a, _ = make(seed=2, manipulations=manips)
    state = a.get_state()
    a.on_episode_start(1)
    # the episode streams are the context's (a restored simulator restores the seed with them)
    b, _, _ = make(seed=2, manipulations=manips, episode=None)
    b.init({k: np.zeros(p.size) for k, p in b.outputs.items()})
    b.set_state(state)
    b.on_episode_start(1)
    np.testing.assert_array_equal(a.landmarks.positions, b.landmarks.positions)


# --------------------------------------------------------------------------- trace


def test_trace_attrs_and_recordables():
    m, outs, _ = make(arena={"kind": "C"})
    attrs = m.trace_attrs()
    assert attrs["size"] == [3.0, 1.2] and attrs["nest"] == [2.8, 0.6]
    assert attrs["feeder"] == [0.2, 0.6]
    assert attrs["landmark_ids"] == ["N1", "N2", "N3", "M1", "M2", "F1", "F2", "F3"]
    obstacles = json.loads(attrs["obstacles"])
    assert len(obstacles) == 3 and len(obstacles[0]) == 4
    assert np.array(attrs["landmark_positions"]).shape == (8, 2)
    pose = m.recordables()["pose"]
    assert pose.shape == (3,)
    before = pose.copy()
    run(m, outs, FWD, 3)
    assert m.recordables()["pose"] is pose and not np.array_equal(pose, before)


def test_outputs_are_written_into_the_given_arrays():
    m, outs, _ = make(arena=EMPTY, start={"position": [2.9, 1.5], "heading_deg": 0.0})
    prox = outs["proximity"]
    run(m, outs, STOP, 1)
    assert outs["proximity"] is prox and prox[0] > 0
    # a new dict of arrays is bound on the next step
    fresh = {k: np.zeros(v.size) for k, v in outs.items()}
    m.step({"motor": np.zeros(4)}, fresh)
    assert fresh["proximity"][0] == pytest.approx(prox[0])


def test_geometry_is_derived_from_the_parameters():
    m, _, _ = make(arena={"kind": "C", "landmark_radius": 0.05},
                   camera={"pixels": 90, "fov_deg": 180}, encounter={"radius": 0.4})
    g = m.geometry()
    assert (g.width, g.height) == (3.0, 1.2)
    assert g.diagonal == pytest.approx(math.hypot(3.0, 1.2))
    assert g.landmark_radius == 0.05 and set(m.layout.radii) == {0.05}
    assert g.pixels == 90 and g.pixel_width == pytest.approx(math.radians(2.0))
    assert (g.r_det, g.hysteresis, g.robot_radius) == (0.4, 0.05, 0.035)
    # the default arena A: 3 x 3 m, the spec's r_det, 2 deg pixels
    d = make()[0].geometry()
    assert d.diagonal == pytest.approx(3.0 * math.sqrt(2.0)) and d.r_det == 0.30
    assert d.pixel_width == pytest.approx(math.radians(2.0))


def test_geometry_landmark_pixels_match_the_camera():
    # a landmark straight ahead at distance d covers the pixels whose centre rays hit it
    m, outs, _ = make(arena={**EMPTY, "landmarks": [{"name": "a", "position": [1.3, 0.5]}]},
                      start={"position": [0.4, 0.5], "heading_deg": 0.0})
    g = m.geometry()
    seen = outs["camera_landmark"].sum()
    assert abs(seen - g.landmark_pixels(0.9)) <= 1.0
    assert g.landmark_pixels(0.30) == pytest.approx(7.66, abs=0.01)  # adaptive.yaml's w(r_det)
    assert g.landmark_pixels(0.01) == pytest.approx(180.0)
