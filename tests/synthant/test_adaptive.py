"""The adaptive layer: the arena's ``camera_colour`` port and ``systems/synthant/adaptive.yaml``.

The circuit is run on ``world.yaml`` + ``adaptive.yaml`` in an explicit arena, with the robot
replaying a straight track past a landmark, so the perception is exactly known. Time
indexing: arrays hold the states after tick t; the camera groups at tick t show the image of
the pose after tick t - 1; encounter_channel is two ticks behind the camera group, encounter
three, encounter_id and its latches five.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from synthant import sensors as S
from synthant.arena import Arena, ArenaParams
from synthant.popcode import von_mises_code

import neurosim
from neurosim.build import build
from neurosim.modules import ModuleContext
from neurosim.simulator import Simulator

ROOT = Path(__file__).resolve().parents[2]
WORLD = ROOT / "systems" / "synthant" / "world.yaml"
ADAPTIVE = ROOT / "systems" / "synthant" / "adaptive.yaml"
DT = 1 / 30
R = 0.04                 # landmark radius (m)
KAPPA, K, SECTORS = 100.0, 24, 36
DEG = math.pi / 180
D_ON = (R / math.sin(8 * DEG), R / math.sin(7 * DEG))    # 8 px first seen:  (0.287, 0.328]
D_OFF = (R / math.sin(6 * DEG), R / math.sin(5 * DEG))   # 5 px first seen:  (0.383, 0.459]
LAG = 3                  # encounter_channel vs the pose whose image it reacts to (ticks)
ID_LAG = 5               # encounter_id and its latches vs the camera group of their image
STEP = 0.15 * DT         # 5 mm per tick
SETTLE = 40              # ticks after which every landmark in view has its identity


def von_mises_by_hand(offset_channels: float) -> float:
    """c_k for a hue ``offset_channels`` channels from channel k, normalised by hand."""
    def u(x):
        return math.exp(KAPPA * (math.cos(2 * math.pi * x / K) - 1))
    return u(offset_channels) / sum(u(offset_channels - j) for j in range(K))


#: share of a landmark's pixels in the three channels around a centred hue: 0.99999
W3C = von_mises_by_hand(0.0) + 2 * von_mises_by_hand(1.0)


# --------------------------------------------------------------------------- the pure function


def test_hue_tuning_hand_values_and_concentration():
    c = von_mises_code([6 / 24, 6.5 / 24], K, KAPPA)
    np.testing.assert_allclose(c.sum(axis=1), 1.0)
    assert c[0, 6] == pytest.approx(von_mises_by_hand(0.0)) == pytest.approx(0.9379, abs=1e-4)
    assert c[0, 5] == pytest.approx(c[0, 7]) == pytest.approx(von_mises_by_hand(1.0))
    assert c[1, 6] == pytest.approx(c[1, 7]) == pytest.approx(0.4994, abs=1e-4)  # split hue
    # every hue: >= 96.9 % in the best pair of adjacent channels, >= 99.9 % in the best three
    c = von_mises_code(np.linspace(0, 1, 721), K, KAPPA)
    pair = c + np.roll(c, -1, axis=1)
    assert pair.max(axis=1).min() == pytest.approx(von_mises_by_hand(0) + von_mises_by_hand(1))
    assert pair.max(axis=1).min() == pytest.approx(0.9689, abs=1e-4)
    w3 = pair + np.roll(c, 1, axis=1)
    assert w3.max(axis=1).min() == pytest.approx(0.9994, abs=1e-4)
    # a neighbour 2.4 channels away (arena A: 36 deg) puts 0.15 % into the window of a peak
    assert w3[np.argmin(np.abs(np.linspace(0, 1, 721) - 2.4 / 24)), 0] < 0.0016


def test_pixel_sectors():
    s = S.pixel_sectors(180, 36)
    np.testing.assert_array_equal(s, np.arange(180) // 5)
    assert (s[89], s[90]) == (17, 18)  # straddle straight ahead like the pixels
    np.testing.assert_array_equal(S.pixel_sectors(90, 36)[:6], [0, 0, 1, 1, 1, 2])  # 2.5 px


def camera_of(centres, hues, pixels=180):
    """Landmark mask and hue image of landmarks at ``centres`` seen from the origin, heading 0."""
    dirs = S.unit_vectors(S.pixel_angles(pixels))
    key = S.ray_circle_key(0.0, 0.0, dirs, np.asarray(centres, float), np.full(len(hues), R))
    lm, hue, _ = S.camera_image(key, np.zeros((0, pixels)), np.asarray(hues, float))
    return lm, hue


def test_camera_colour_of_a_landmark_ahead_by_hand():
    # at 0.30 m the half-width is asin(0.04/0.3) = 7.66 deg: the pixel centres at +-1, +-3,
    # +-5, +-7 deg, i.e. pixels 86..93, four in sector 17 (85..89) and four in 18 (90..94);
    # hue 90 deg = 0.25 turn = channel 6
    lm, hue = camera_of([[0.3, 0.0]], [0.25])
    np.testing.assert_array_equal(np.flatnonzero(lm), np.arange(86, 94))
    m = S.camera_colour(lm, hue, S.pixel_sectors(180, SECTORS), SECTORS, K, KAPPA)
    assert m.shape == (SECTORS * K,)
    cells = m.reshape(K, SECTORS)           # index = channel * sectors + sector
    assert cells.sum() == pytest.approx(8.0)
    np.testing.assert_allclose(cells.sum(axis=0)[[17, 18]], [4.0, 4.0])
    assert cells[:, [17, 18]].sum() == pytest.approx(8.0)   # nothing in other sectors
    np.testing.assert_allclose(cells[6, 17:19], 4 * von_mises_by_hand(0.0))
    np.testing.assert_allclose(cells[[5, 7], 17], 4 * von_mises_by_hand(1.0))
    assert cells[5:8].sum() == pytest.approx(8 * W3C)


def test_camera_colour_empty_behind_and_two_landmarks():
    sec = S.pixel_sectors(180, SECTORS)
    out = np.full(SECTORS * K, 7.0)  # a dirty buffer is overwritten
    lm, hue = camera_of(np.zeros((0, 2)), [])
    S.camera_colour(lm, hue, sec, SECTORS, K, KAPPA, out=out)
    assert not out.any()
    # straight behind at 0.5 m (+-1, +-3 deg about 180): pixels 178, 179, 0, 1 -> sectors 35, 0
    lm, hue = camera_of([[-0.5, 0.0]], [0.5])
    cells = S.camera_colour(lm, hue, sec, SECTORS, K, KAPPA).reshape(K, SECTORS)
    np.testing.assert_allclose(cells.sum(axis=0)[[35, 0]], [2.0, 2.0])
    assert cells[12].sum() == pytest.approx(4 * von_mises_by_hand(0.0))
    # two landmarks, left (90 deg, 4 px at 0.5 m) and right: each in its own sectors and hue
    lm, hue = camera_of([[0.0, 0.5], [0.0, -1.0]], [0.25, 0.75])
    cells = S.camera_colour(lm, hue, sec, SECTORS, K, KAPPA).reshape(K, SECTORS)
    assert cells.sum() == pytest.approx(lm.sum())
    assert cells[5:8, 26:28].sum() == pytest.approx(4 * W3C)
    assert cells[17:20, 8:10].sum() == pytest.approx(2 * W3C)


def test_arena_port_is_the_function_of_its_own_image():
    arena = {"kind": "explicit", "nest": [0.4, 0.5], "feeder": [2.5, 2.5],
             "landmarks": [{"name": "A", "position": [1.3, 1.5], "hue_deg": 90.0},
                           {"name": "B", "position": [1.0, 2.2], "hue_deg": 200.0}]}
    for camera, size in (({}, 864), ({"colour_sectors": 12, "colour_channels": 8}, 96)):
        ctx = ModuleContext(name="arena", dt=DT, rng=np.random.default_rng(0))
        m = Arena(ArenaParams(arena=arena, camera=camera,
                              start={"position": [1.0, 1.5], "heading_deg": 30.0}), ctx)
        outs = {k: np.zeros(p.size) for k, p in m.outputs.items()}
        m.init(outs)
        m.on_episode_start(0)
        for _ in range(3):
            m.step({"motor": np.array([1.0, 0, 0.3, 0])}, outs)
        assert m.outputs["camera_colour"].size == size
        p = m.params.camera
        expected = S.camera_colour(outs["camera_landmark"], outs["camera_hue"],
                                   S.pixel_sectors(p.pixels, p.colour_sectors),
                                   p.colour_sectors, p.colour_channels, p.colour_kappa)
        np.testing.assert_array_equal(outs["camera_colour"], expected)
        assert outs["camera_colour"].sum() == pytest.approx(outs["camera_landmark"].sum())
        assert outs["camera_landmark"].sum() > 10


# --------------------------------------------------------------------------- the circuit

OUT = ("cam_landmark", "identity", "landmark_size", "encounter", "encounter_channel",
       "encounter_id", "encounter_size", "encounter_bearing")


def straight_track(path, y=1.35, x0=0.3, x1=2.7):
    """Drive along y at 0.15 m/s, heading +x (the landmark at (1.5, 1.5) passes at 0.15 m)."""
    xs = np.arange(x0, x1, STEP)
    with open(path, "w") as f:
        f.write("t,x,y,heading\n")
        for k, x in enumerate(xs):
            f.write(f"{k * DT!r},{float(x)!r},{y},0.0\n")
    return len(xs)


def simulate(tmp_path, landmarks, noise=0.0, seed=1, episodes=1, x1=2.7):
    """Run world + adaptive on the straight track; return the recorded outputs and poses."""
    track = tmp_path / "track.csv"
    n = straight_track(track, x1=x1)
    arena = {"kind": "explicit", "width": 3.0, "height": 3.0, "nest": [0.2, 0.2],
             "feeder": [2.8, 2.8],
             "landmarks": [{"name": f"L{i}", "position": list(p), "hue_deg": h}
                           for i, (p, h) in enumerate(landmarks)]}
    system = tmp_path / "system.yaml"
    system.write_text(
        f"neurosim: 1\nname: adaptive_test\ndt: {DT!r}\nseed: {seed}\n"
        f"include: [{json.dumps(str(WORLD))}, {json.dumps(str(ADAPTIVE))}]\n"
        f"episodes: {{count: {episodes}, timeout: {n - 1}}}\n"
        "processes:\n  arena:\n    module:\n      params:\n"
        f"        arena: {json.dumps(arena)}\n"
        f"        replay: {json.dumps(str(track))}\n"
        f"        camera: {{hue_noise_deg: {noise}}}\n"
        "        end_on_goal: false\n")
    sim = Simulator(build(neurosim.load(system)))
    groups, arena_module = sim.built.groups, sim.built.modules["arena"].module
    rec = {name: [] for name in (*OUT, "pose")}
    for _ in range(episodes * (n - 1)):
        sim.run(1)
        for name in OUT:
            rec[name].append(groups[name].states["act"].copy())
        rec["pose"].append(arena_module.pose.copy())
    out = {k: np.array(v) for k, v in rec.items()}
    # ticks of each episode, without its last one: the states read after that tick are
    # already reset for the next episode
    out["runs"] = [slice(start, end) for _, start, end, _ in sim.episodes]
    return out


def hysteresis(counts, on=8, off=5):
    """On after two images of >= ``on`` pixels, off at an image of <= ``off``."""
    state, out, before = 0, [], 0
    for c in counts:
        state = 1 if (c >= on and before >= on) else (0 if c <= off else state)
        before = c
        out.append(state)
    return np.array(out)


def periods(x):
    """(start, end) ticks of the on-periods of a 0/1 sequence (end exclusive)."""
    d = np.diff(np.concatenate([[0], x.astype(int), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


LM = (1.5, 1.5)


@pytest.fixture(scope="module")
def one_pass(tmp_path_factory):
    return simulate(tmp_path_factory.mktemp("pass"), [(LM, 90.0)])


@pytest.fixture(scope="module")
def noisy_passes(tmp_path_factory):
    return [simulate(tmp_path_factory.mktemp(f"noisy{s}"), [(LM, 90.0)], noise=3.0, seed=s)
            for s in range(3)]


def distance(rec, p=LM):
    return np.hypot(rec["pose"][:, 0] - p[0], rec["pose"][:, 1] - p[1])


def test_encounter_turns_on_at_r_det_and_off_beyond_r_det_plus_5cm(one_pass):
    rec = one_pass
    chan = rec["encounter_channel"]
    count = rec["cam_landmark"].sum(axis=1)
    d = distance(rec)
    assert not np.delete(chan, 6, axis=1).any()       # only the landmark's channel
    (t_on, t_off), = periods(chan[:, 6])
    # exactly the hysteresis on the pixel count (on: >= 8 px on two images, off: <= 5 px),
    # 2 ticks later; the encounter cell (any channel) one tick after that
    np.testing.assert_array_equal(chan[2:, 6], hysteresis(count)[:-2])
    np.testing.assert_array_equal(rec["encounter"][1:, 0], chan[:-1, 6])
    # the image that switches it was taken LAG ticks earlier, inside the geometric bands: on
    # at r_det (one pixel of quantisation), off beyond r_det + 0.05 (docs/model.md §1.1)
    d_on, d_off = d[t_on - LAG], d[t_off - LAG]
    assert D_ON[0] < d_on <= D_ON[1]
    assert D_OFF[0] < d_off <= D_OFF[1]
    assert (round(d_on, 3), round(d_off, 3)) == (0.300, 0.413)
    assert chan[d > D_OFF[1] + LAG * STEP, 6].sum() == 0
    assert chan[d < D_ON[0] - LAG * STEP, 6].all()


def test_one_encounter_per_pass_with_hue_noise(one_pass, noisy_passes):
    for rec in noisy_passes:
        enc = rec["encounter"][:, 0]
        assert periods(enc) == periods(one_pass["encounter"][:, 0])  # the count has no noise
        assert not np.delete(rec["encounter_channel"], 6, axis=1).any()


def test_identity_one_stable_winner_at_the_landmarks_hue(one_pass, noisy_passes):
    for rec in (one_pass, *noisy_passes):
        ident = rec["identity"][SETTLE:]
        assert (ident.sum(axis=1) == 1).all()          # one winner at every tick
        assert (ident[:, 6] == 1).all()                 # 90 deg = channel 6, the whole pass
    # it starts once the landmark has been in view for 27 ticks (tick 0 = first image)
    first = np.flatnonzero(one_pass["identity"].any(axis=1))[0]
    assert 27 <= first <= 31


def test_landmark_size_is_the_pixel_count_and_codes_the_range(one_pass):
    rec = one_pass
    count = rec["cam_landmark"].sum(axis=1)
    size = rec["landmark_size"][SETTLE:]
    assert (size[:, np.arange(K) != 6] == 0).all()     # only the winner carries a size
    # size(t) is the window of the image of tick t - 1: W3C = 0.99999 of its pixels
    np.testing.assert_allclose(size[:, 6], W3C * count[SETTLE - 1:-1], rtol=1e-9)
    # range code rho = R / sin(size * 1 deg): the true distance (pose of that image, 2 ticks
    # back) lies within one pixel of quantisation, w in [count - 1, count + 1]
    n = np.rint(size[:, 6])
    d = distance(rec)[SETTLE - 2:-2]
    near = d < 1.0
    assert (R / np.sin((n[near] + 1) * DEG) <= d[near]).all()
    assert (d[near] <= R / np.sin((n[near] - 1) * DEG)).all()
    assert n.max() == 16  # closest approach 0.15 m: w = 15.5 px


def test_encounter_id_names_the_passed_landmark(one_pass, noisy_passes):
    for rec in (one_pass, *noisy_passes):
        eid, chan = rec["encounter_id"], rec["encounter_channel"]
        # three ticks after encounter_channel, on channel 6 only
        np.testing.assert_array_equal(eid[3:, 6], chan[:-3, 6])
        assert not np.delete(eid, 6, axis=1).any()


def test_latches_hold_the_onset_image_for_the_encounter(one_pass, noisy_passes):
    for rec in (one_pass, *noisy_passes):
        eid = rec["encounter_id"][:, 6]
        size = rec["encounter_size"]
        bearing = rec["encounter_bearing"].reshape(-1, K, SECTORS)   # [t, channel, sector]
        count = rec["cam_landmark"].sum(axis=1)
        (t_on, t_off), = periods(eid)
        # nothing outside the encounter, and only the encountered channel within it
        for arr in (size, bearing):
            assert not arr[:t_on].any() and not arr[t_off:].any()
        assert not np.delete(size, 6, axis=1).any() and not np.delete(bearing, 6, axis=1).any()
        # from the edge on, one value for the whole encounter: the onset image, ID_LAG ticks
        # before the edge (pose one tick before that)
        t_img = t_on - ID_LAG
        assert (size[t_on:t_off, 6] == size[t_on, 6]).all()
        assert (bearing[t_on:t_off, 6] == bearing[t_on, 6]).all()
        assert size[t_on, 6] == pytest.approx(W3C * count[t_img], rel=1e-3)
        assert count[t_img] == 8
        b = bearing[t_on, 6]
        x, y, th = rec["pose"][t_img - 1]
        beta = math.atan2(LM[1] - y, LM[0] - x) - th
        centres = (np.arange(SECTORS) + 0.5) * 10 * DEG - math.pi
        mean = math.atan2(b @ np.sin(centres), b @ np.cos(centres))
        assert abs(S.wrap_angle(mean - beta)) < 5 * DEG


def test_a_near_neighbour_in_hue_starts_no_second_encounter(tmp_path):
    # 90 deg (channel 6) passed at 0.15 m and 120 deg (channel 8, arena A's spacing of
    # winners two channels apart) at 0.45 m: with hue noise the near landmark's mass reaches
    # channel 7 and the window of 8 now and then, but 8 is never encountered
    for seed in (1, 2):
        rec = simulate(tmp_path, [(LM, 90.0), ((1.5, 1.8), 120.0)], noise=3.0, seed=seed)
        assert (rec["identity"][SETTLE:, [6, 8]] == 1).all()
        np.testing.assert_array_equal(np.flatnonzero(rec["encounter_id"].any(axis=0)), [6])
        assert len(periods(rec["encounter_id"][:, 6])) == 1


def test_two_landmarks_of_distant_hues_keep_two_winners(tmp_path):
    # L1 (90 deg, ch 6) passed at 0.15 m on the left, L2 (135 deg, ch 9: three channels
    # apart) >= 0.75 m away on the right, never behind L1
    rec = simulate(tmp_path, [(LM, 90.0), ((1.5, 0.6), 135.0)])
    ident = rec["identity"][SETTLE:]
    assert (ident.sum(axis=1) == 2).all()
    assert (ident[:, [6, 9]] == 1).all()
    np.testing.assert_array_equal(np.flatnonzero(rec["encounter_id"].any(axis=0)), [6])
    size = rec["landmark_size"][SETTLE:]
    assert size[:, 9].max() < 5 < size[:, 6].max()  # L2 stays small, L1 comes close
    assert len(periods(rec["encounter"][:, 0])) == 1


def test_two_mid_size_landmarks_of_neighbouring_hues_are_no_encounter(tmp_path):
    # arena A's hue spacing, 36 deg = 2.4 channels (54 and 90 deg: channels 3.6 and 6), both
    # passed at 0.42 m (5-6 px each) at the same time: two winners, and no window holds both
    for noise in (0.0, 3.0):
        rec = simulate(tmp_path, [((1.5, 1.77), 90.0), ((1.5, 0.93), 54.0)], noise=noise)
        ident = rec["identity"][SETTLE:]
        assert (ident.sum(axis=1) == 2).all() and (ident[:, [4, 6]] == 1).all()
        assert rec["cam_landmark"].sum(axis=1).max() >= 11     # together >= 8 px
        assert not rec["encounter"].any() and not rec["encounter_id"].any()
        size = rec["landmark_size"][:, 4]
        if noise == 0.0:  # 5-6 px of its own plus 3.1 % of the neighbour's: < 6.5
            assert 5 < size.max() < 6.5
        else:  # hue noise can push the neighbour's mass into the window for a tick
            assert np.median(size[size > 0]) < 6.0 and (size > 6.5).mean() < 0.05


def test_split_hue_gives_one_winner(tmp_path):
    # 97.5 deg sits exactly between channels 6 and 7: one of them wins, for the whole pass
    for noise in (0.0, 3.0):
        rec = simulate(tmp_path, [(LM, 97.5), ((1.5, 0.6), 270.0)], noise=noise)
        ident = rec["identity"][SETTLE:]
        assert (ident.sum(axis=1) == 2).all()
        assert (ident[:, 18] == 1).all()
        winner = np.flatnonzero(ident[0, 5:9]) + 5
        assert len(winner) == 1 and winner[0] in (6, 7)
        assert (ident[:, winner[0]] == 1).all()


def test_same_identity_when_passed_again(tmp_path):
    # two runs (episodes) along the same track: identity is reset in between and acquired
    # anew; 100 deg lies 2.5 deg from the 6|7 channel boundary, so the averaged hue decides
    for noise, seed in ((0.0, 1), (3.0, 4), (3.0, 5)):
        rec = simulate(tmp_path, [(LM, 100.0)], noise=noise, seed=seed, episodes=2)
        assert len(rec["runs"]) == 2
        for run in rec["runs"]:
            ident = rec["identity"][run][SETTLE:]
            assert (ident.sum(axis=1) == 1).all() and (ident[:, 7] == 1).all()
            assert len(periods(rec["encounter"][run, 0])) == 1
            np.testing.assert_array_equal(
                np.flatnonzero(rec["encounter_id"][run].any(axis=0)), [7])


def test_no_encounter_carried_into_the_next_run(tmp_path):
    # the run ends at the landmark, inside an encounter; the next starts 1.2 m away
    rec = simulate(tmp_path, [(LM, 90.0)], episodes=2, x1=1.5)
    first, second = rec["runs"]
    enc = rec["encounter"][:, 0]
    assert enc[first][-1] == 1
    assert periods(enc[second]) == periods(enc[first])  # the same pass, from its tick 0
    for name in ("encounter_id", "identity", "encounter_size", "encounter_bearing",
                 "landmark_size"):
        assert not rec[name][second][:20].any()
