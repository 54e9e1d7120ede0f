"""The ``synthant.contextual`` module: encounters, memory target, search, trace, checkpoints;
and ``synthant.route_noise``."""

import math
import pickle
from types import MappingProxyType

import numpy as np
import pytest
from synthant.arena import Arena, ArenaParams
from synthant.contextual import (
    BEHAVIOURS,
    Contextual,
    ContextualParams,
    RouteNoise,
    RouteNoiseParams,
)
from synthant.memory import MemoryParams
from synthant.popcode import decode_angle, decode_vector, vector_code

import neurosim
from neurosim.build import build
from neurosim.errors import BuildError, ConfigError, SimulationError
from neurosim.modules import ModuleContext
from neurosim.simulator import Simulator

DT = 1 / 30
N = 8
NC, NS = 24, 36
D = 3.0 * math.sqrt(2.0)   # arena A's diagonal, from the arena's geometry
R = 0.04
LM = 3  # identity channel of the test landmark


def size_for(rho):
    """Pixel count (2 deg each) that codes range rho."""
    return math.degrees(math.asin(R / rho))


def hda_for(v, path=2.0):
    """Accumulators that decode to v (any common offset)."""
    return path + vector_code(v, N)


def compass_for(theta):
    return (1.0 + np.cos(theta - 2 * np.pi * np.arange(N) / N)) / 2.0


def bearing_for(beta_deg):
    """Sector profile with centroid beta (two neighbouring sectors split linearly)."""
    b = np.zeros(NS)
    x = (beta_deg + 180.0) / 10.0 - 0.5
    s = math.floor(x)
    f = x - s
    b[s % NS] += 10 * (1 - f)
    b[(s + 1) % NS] += 10 * f
    return b


def arena_peer():
    """A default arena (A: 3 x 3 m, R = 0.04 m, 2 deg pixels, r_det 0.30 m) to read facts from."""
    return Arena(ArenaParams(), ModuleContext(name="arena", dt=DT, rng=np.random.default_rng(0)))


class Driver:
    """Steps the module with hand-made inputs, one tick per call."""

    def __init__(self, seed=0, **params):
        self.ctx = ModuleContext(name="contextual", dt=DT, rng=np.random.default_rng(seed),
                                 seed=seed)
        self.mod = Contextual(ContextualParams(**params), self.ctx)
        self.ctx.peers = MappingProxyType({"arena": arena_peer(), "contextual": self.mod})
        self.out = {k: np.zeros(p.size) for k, p in self.mod.outputs.items()}
        self.mod.init(self.out)
        self.episode = -1

    def start(self):
        self.episode += 1
        self.ctx.episode = self.episode
        self.mod.on_episode_start(self.episode)

    def end(self, outcome="goal"):
        return self.mod.on_episode_end(self.episode, outcome)

    def step(self, pos=(0.0, 0.0), heading=0.0, ident=None, rho=None, beta_deg=None,
             feeder=False, odour=False, local=(0.0, 0.0), also=(), seen_from=None,
             behaviour="explore"):
        """One tick; ``also``: more (ident, rho, beta_deg) latched at the same time;
        ``seen_from``: (position, heading) of the onset image (default: this tick's)."""
        enc = np.zeros(NC)
        size = np.zeros(NC)
        bearing = np.zeros((NC, NS))
        for k, rh, be in ([(ident, rho, beta_deg)] if ident is not None else []) + list(also):
            enc[k] = 1.0
            if rh is not None:
                size[k] = size_for(rh)
            if be is not None:
                bearing[k] = bearing_for(be)
        onset_pos, onset_heading = seen_from if seen_from is not None else (pos, heading)
        gate = np.zeros(len(BEHAVIOURS))
        gate[BEHAVIOURS.index(behaviour)] = 1.0
        inputs = {"encounter_id": enc, "encounter_size": size,
                  "encounter_bearing": bearing.ravel(),
                  "onset_hda_global": hda_for(onset_pos),
                  "onset_compass": compass_for(onset_heading), "behaviour": gate,
                  "hda_local": hda_for(local, 1.0), "hda_global": hda_for(pos),
                  "contact": np.array([0.0, float(feeder)]),
                  "odour_on": np.array([float(odour)])}
        self.mod.step(inputs, self.out)
        self.ctx.tick += 1
        return self.out

    def events(self, kind):
        return [p for (_, _, k, p) in self.ctx.events if k == kind]

    def pass_landmark(self, pos, heading, rho, beta_deg, ticks=5, ident=LM, **kw):
        for _ in range(ticks):
            self.step(pos, heading, ident, rho, beta_deg, **kw)
        self.step(pos, heading)  # encounter off

    def first_run(self):
        """Nest -> landmark at (1, 0.3), perceived from (1, 0) heading north -> feeder (2, 1)."""
        self.start()
        self.step((0.0, 0.0))
        self.pass_landmark((1.0, 0.0), math.pi / 2, 0.3, 0.0)
        self.step((2.0, 1.0), feeder=True)
        return self.end()


def dec(code):
    return decode_vector(code)


def test_helpers_decode():
    np.testing.assert_allclose(dec(hda_for((0.7, -0.2))), [0.7, -0.2], atol=1e-12)
    assert decode_angle(compass_for(2.5)) == pytest.approx(2.5)


def test_p_obs_is_the_geometry():
    d = Driver()
    d.start()
    pos, heading, rho, beta = np.array([1.0, 0.5]), math.radians(30.0), 0.29, 90.0
    d.step(pos, heading, LM, rho, beta)
    (ev,) = d.events("encounter")
    ang = heading + math.radians(beta)
    expected = pos + rho * np.array([math.cos(ang), math.sin(ang)])
    assert [ev["x"], ev["y"]] == pytest.approx(expected.tolist(), abs=1e-9)
    assert ev["id"] == LM and ev["new"] and ev["stored"]
    np.testing.assert_allclose(d.mod.memory.stm[-1].P, expected, atol=1e-9)
    np.testing.assert_allclose(d.mod.memory.stm[-1].G, pos, atol=1e-9)


def test_every_rising_edge_is_one_encounter():
    # the circuit holds one on-period per pass (adaptive.yaml): the module re-arms nothing
    d = Driver()
    d.start()
    for _ in range(20):
        d.step((1.0, 0.0), 0.0, LM, 0.3, 0.0)
    assert len(d.events("encounter")) == 1
    d.step((1.0, 0.0))
    d.step((1.0, 0.0), 0.0, LM, 0.3, 0.0)
    assert len(d.events("encounter")) == 2


def test_a_goal_run_is_stored_at_the_feeder_edge_not_at_episode_end():
    # the closing tick carries feeder contact here; the episode's end stores nothing itself
    d = Driver()
    d.start()
    for _ in range(5):
        d.step((1.0, 0.0))
    d.mod.on_episode_end(0, "goal")
    assert d.events("sequence") == [] and len(d.mod.memory.ltm) == 0
    d.start()
    d.step((1.0, 0.0))
    d.step((2.0, 1.0), feeder=True)
    assert len(d.events("sequence")) == 1 and len(d.mod.memory.ltm) == 1
    d.step((2.0, 1.0), feeder=True)  # once per run: only the contact edge stores
    d.mod.on_episode_end(1, "goal")
    assert len(d.events("sequence")) == 1


def test_encounter_is_taken_on_its_edge_from_the_onset_pose():
    d = Driver()
    d.start()
    # the latches hold the onset image, seen from (0.95, 0) heading 90 deg; this tick the
    # robot is at (1, 0) heading 0: p_obs uses the pose the image was seen from, B and G
    # are this tick's
    d.step((1.0, 0.0), 0.0, LM, 0.3, 0.0, local=(0.4, 0.1),
           seen_from=((0.95, 0.0), math.pi / 2))
    (ev,) = d.events("encounter")
    assert [ev["x"], ev["y"]] == pytest.approx([0.95, 0.3])
    assert ev["range"] == pytest.approx(0.3) and ev["bearing"] == pytest.approx(0.0, abs=1e-9)
    seg = d.mod.memory.stm[-1]
    np.testing.assert_allclose(decode_vector(seg.B), [0.4, 0.1], atol=1e-12)
    np.testing.assert_allclose(seg.G, [1.0, 0.0], atol=1e-12)


def test_two_landmarks_in_range_at_once_are_two_encounters_with_their_own_bearings():
    d = Driver()
    d.start()
    other = LM + 4
    for _ in range(5):  # LM ahead, in range
        d.step((1.0, 0.0), 0.0, LM, 0.3, 0.0)
    for _ in range(5):  # still in range while the other one comes up on the left
        d.step((1.0, 0.0), 0.0, LM, 0.3, 0.0, also=[(other, 0.3, 90.0)])
    evs = d.events("encounter")
    assert [e["id"] for e in evs] == [LM, other]
    assert [evs[0]["x"], evs[0]["y"]] == pytest.approx([1.3, 0.0], abs=1e-6)
    assert [evs[1]["x"], evs[1]["y"]] == pytest.approx([1.0, 0.3], abs=1e-6)


def test_an_edge_without_its_latched_geometry_is_an_error():
    d = Driver()
    d.start()
    with pytest.raises(SimulationError, match="latched size"):
        d.step((1.0, 0.0), 0.0, LM)


def test_the_arena_geometry_is_read_not_configured():
    # arena C: diagonal hypot(3, 1.2), so a 0.5 m displacement is d = 0.5 / 3.23
    d = Driver()
    c = Arena(ArenaParams(arena={"kind": "C"}),
              ModuleContext(name="arena", dt=DT, rng=np.random.default_rng(0)))
    e = Contextual(ContextualParams(), ModuleContext(name="contextual", dt=DT,
                                                     rng=np.random.default_rng(0)))
    e.ctx.peers = MappingProxyType({"world": c})
    assert e.memory_params.diagonal == pytest.approx(math.hypot(3.0, 1.2))
    assert d.mod.memory_params.diagonal == pytest.approx(D)
    assert e.grid.psi[-1] == pytest.approx(math.hypot(3.0, 1.2))
    with pytest.raises(ValueError, match="come.*from the arena"):
        ContextualParams(memory={"diagonal": 5.0})
    lonely = Contextual(ContextualParams(), ModuleContext(name="contextual", dt=DT,
                                                          rng=np.random.default_rng(0)))
    with pytest.raises(ConfigError, match="synthant.arena"):
        lonely.init({})


def test_mode_records_the_circuits_winning_gate():
    d = Driver()
    d.start()
    codes = {}
    for b in BEHAVIOURS:
        d.step((0.0, 0.0), behaviour=b)
        codes[b] = d.mod.recordables()["mode"][0]
    assert codes == {"avoid": 5.0, "feeder_approach": 4.0, "search": 3.0, "memory": 2.0,
                     "vector": 1.0, "explore": 0.0}
    assert d.mod.trace_attrs()["mode_labels"] == [
        "explore", "vector", "memory", "search", "feeder_approach", "avoid"]


def test_memory_target_points_to_the_stored_goal():
    d = Driver()
    d.first_run()
    assert len(d.mod.memory.ltm) == 1 and d.events("sequence")[0]["segments"] == 2
    d.start()
    out = d.step((0.0, 0.0))
    assert out["memory_on"][0] == 0.0
    assert out["vector_on"][0] == 1.0
    np.testing.assert_allclose(dec(out["vector_target"]), [2.0, 1.0], atol=1e-9)
    out = d.step((1.0, 0.0), math.pi / 2, LM, 0.3, 0.0)
    assert out["memory_on"][0] == 1.0
    np.testing.assert_allclose(dec(out["memory_target"]), [1.0, 1.0], atol=0.05)
    out = d.step((1.5, 0.4))
    np.testing.assert_allclose(dec(out["memory_target"]), [0.5, 0.6], atol=0.05)
    np.testing.assert_allclose(dec(out["vector_target"]), [0.5, 0.6], atol=1e-9)
    ans = out["answer"].reshape(36, 20)
    assert ans.sum() == pytest.approx(1.0)
    a, k = np.unravel_index(np.argmax(ans), ans.shape)
    assert abs(a * 10.0 - math.degrees(math.atan2(0.7, 1.0))) <= 10.0
    assert abs(d.mod.grid.psi[k] - math.hypot(1.0, 0.7)) <= d.mod.grid.psi[1]


def test_moved_landmark_is_a_violation_and_starts_a_search():
    lam = 8.0
    d = Driver(memory=MemoryParams(**{"lambda": lam}))
    d.first_run()
    d.start()
    d.step((0.0, 0.0))
    out = d.step((1.0, 0.5), math.pi / 2, LM, 0.3, 0.0)  # perceived at (1, 0.8): 0.5 m off
    (ev,) = [e for e in d.events("encounter") if d.episode == 1 and e["d"] is not None]
    assert ev["d"] == pytest.approx(0.5 / D, abs=1e-9)
    assert ev["r_after"] == pytest.approx(ev["r_before"] * math.exp(-lam * ev["d"]))
    (vi,) = d.events("violation")
    assert vi["cause"] == "displaced" and vi["id"] == LM
    (st,) = [s for s in d.events("search") if s["phase"] == "start"]
    assert st["cause"] == "missing" and st["con"] == pytest.approx(ev["r_after"])
    assert out["search_on"][0] == 1.0
    # the search's direction, written 0.5 m long whatever the flight (search_steer_length)
    assert np.linalg.norm(dec(out["search_target"])) == pytest.approx(0.5)
    assert out["confidence"][0] == pytest.approx(ev["r_after"])
    assert d.events("search_anchor")[0]["cause"] == "start"
    out = d.step((1.0, 0.0), math.pi / 2, odour=True)  # odour pre-empts it
    assert out["search_on"][0] == 0.0
    assert d.events("search")[-1] == pytest.approx(
        {"phase": "end", "ended": "odour", "con": ev["r_after"], "duration": DT})


def test_search_seeded_above_eps_ends_at_once():
    d = Driver()  # lambda = 2: r = 0.79 > eps after one 0.5 m displacement
    d.first_run()
    d.start()
    d.step((1.0, 0.5), math.pi / 2, LM, 0.3, 0.0)
    assert [s["phase"] for s in d.events("search")] == ["start", "end"]
    assert d.events("search")[-1]["ended"] == "confident"
    assert d.out["search_on"][0] == 0.0


def test_violation_search_off_and_unmoved_landmark():
    d = Driver(violation_search="off", memory=MemoryParams(**{"lambda": 8.0}))
    d.first_run()
    d.start()
    d.step((1.0, 0.5), math.pi / 2, LM, 0.3, 0.0)
    assert len(d.events("violation")) == 1 and d.events("search") == []
    e = Driver()
    e.first_run()
    e.start()
    e.step((1.0, 0.0), math.pi / 2, LM, 0.3, 0.0)
    assert e.events("violation") == [] and e.events("search") == []
    assert e.mod.memory.reliability(LM) == 1.0


def test_missing_landmark_fires_once_and_not_under_odour():
    for odour in (False, True):
        d = Driver()
        d.first_run()
        d.start()
        for x in np.linspace(0.5, 1.5, 41):  # passes (1, 0.3) at 0.1 m, never perceives it
            d.step((x, 0.2), 0.0, odour=odour)
        miss = d.events("missing")
        if odour:
            assert miss == [] and d.events("search") == []
            continue
        assert len(miss) == 1 and miss[0]["id"] == LM
        assert [miss[0]["x"], miss[0]["y"]] == pytest.approx([1.0, 0.3])
        assert miss[0]["r_after"] == pytest.approx(math.exp(-2.0))
        (st,) = d.events("search")
        assert st["cause"] == "missing" and st["theta"] == 20.0


@pytest.mark.parametrize("origin, at", [("robot", (1.0, 0.0)), ("landmark", (1.0, 0.3))])
def test_a_low_confidence_search_is_anchored_where_lc_origin_says(origin, at):
    d = Driver(lc_origin=origin)
    d.first_run()
    d.start()
    for x in np.linspace(0.5, 1.5, 41):  # run 2: LM missing, r = e^-2 < r_low
        d.step((x, 0.2), 0.0)
    d.end()
    d.start()  # run 3: LM seen in place from (1, 0): a low-confidence violation
    d.pass_landmark((1.0, 0.0), math.pi / 2, 0.3, 0.0)
    st = [s for s in d.events("search") if s["phase"] == "start"][-1]
    assert st["cause"] == "low_confidence"
    assert [st["x"], st["y"]] == pytest.approx(at, abs=1e-6)
    anchor = d.events("search_anchor")[-1]
    assert anchor["cause"] == "start" and [anchor["x"], anchor["y"]] == pytest.approx(at, abs=1e-6)


def test_reliability_per_episode_with_nan_for_unseen():
    d = Driver()
    assert d.mod.episode_recordables() == {"reliability": (NC,), "goal_vectors": (NC, 2),
                                           "t_ret": (NC,)}
    first = d.first_run()
    row = first["reliability"]
    assert row.shape == (NC,)
    assert row[LM] == 1.0 and np.isnan(np.delete(row, LM)).all()
    # the §4.1 readout: L -> feeder = G_goal - P_L = (2, 1) - (1, 0.3), last seen in run 1
    np.testing.assert_allclose(first["goal_vectors"][LM], [1.0, 0.7], atol=1e-9)
    assert np.isnan(np.delete(first["goal_vectors"], LM, axis=0)).all()
    assert first["t_ret"][LM] == 1.0 and np.isnan(np.delete(first["t_ret"], LM)).all()
    d.start()
    d.step((1.0, 0.5), math.pi / 2, LM, 0.3, 0.0)
    row = d.end("timeout")["reliability"]
    assert row[LM] == pytest.approx(math.exp(-2.0 * 0.5 / D))
    attrs = d.mod.trace_attrs()
    assert len(attrs["landmark_ids"]) == NC and attrs["landmark_ids"][1] == "hue_015"
    assert len(attrs["answer_angles_deg"]) == 36 and len(attrs["answer_distances"]) == 20


def _trajectory(d, ticks):
    """Wander under the search's own targets; record every output."""
    rows = []
    pos = np.array([1.0, 0.0])
    for _ in range(ticks):
        t = dec(d.out["search_target"])
        n = np.linalg.norm(t)
        if n > 0:
            pos = pos + 0.15 * DT * t / n
        out = d.step(tuple(pos), math.atan2(t[1], t[0]) if n else 0.0)
        rows.append(np.concatenate([out[k] for k in sorted(out)]))
    return np.array(rows)


def test_route_noise_is_an_ou_process_published_as_cos_and_sin():
    tau, sigma = 3.0, 20.0
    ctx = ModuleContext(name="route_noise", dt=DT, rng=np.random.default_rng(0), seed=4)
    m = RouteNoise(RouteNoiseParams(sigma_deg=sigma, tau=tau, training_sigma_deg=50.0,
                                    training_runs=1), ctx)
    out = {"heading_noise": np.zeros(2)}
    m.init(out)
    assert out["heading_noise"].tolist() == [1.0, 0.0]
    runs = []
    for episode in (0, 1):
        m.on_episode_start(episode)
        n = []
        for _ in range(30000):
            m.step({}, out)
            n.append(m.recordables()["heading_noise"][0])
            assert out["heading_noise"] == pytest.approx([math.cos(n[-1]), math.sin(n[-1])])
        runs.append(np.array(n[1000:]))
    # stationary s.d. sigma (50 deg in the training run); lag-1 autocorrelation e^(-dt/tau);
    # 29000 correlated samples (~ 300 independent ones) give the s.d. to ~ 5 %
    for n, s in zip(runs, (50.0, sigma), strict=True):
        assert np.std(n) == pytest.approx(math.radians(s), rel=0.15)
        assert np.corrcoef(n[:-1], n[1:])[0, 1] == pytest.approx(math.exp(-DT / tau), abs=2e-3)
    # a checkpoint continues bit-identically
    snap = pickle.dumps(m.get_state())
    ref = [m.step({}, out) or out["heading_noise"].copy() for _ in range(300)]
    m2 = RouteNoise(m.params, ModuleContext(name="route_noise", dt=DT,
                                            rng=np.random.default_rng(1), seed=5))
    m2.set_state(pickle.loads(snap))
    out2 = {"heading_noise": np.zeros(2)}
    got = [m2.step({}, out2) or out2["heading_noise"].copy() for _ in range(300)]
    np.testing.assert_array_equal(got, ref)


def test_checkpoint_continues_bit_identically():
    d = Driver(memory=MemoryParams(**{"lambda": 8.0}))
    d.first_run()
    d.start()
    d.step((1.0, 0.5), math.pi / 2, LM, 0.3, 0.0)
    assert d.mod.search.active
    _trajectory(d, 50)
    snap = pickle.dumps(d.mod.get_state())
    # the outputs of the checkpoint tick live in the simulator's arrays (its checkpoint)
    out_snap = {k: v.copy() for k, v in d.out.items()}
    tick = d.ctx.tick
    ref = _trajectory(d, 300)
    e = Driver(seed=99, memory=MemoryParams(**{"lambda": 8.0}))
    e.episode, e.ctx.episode, e.ctx.tick = 1, 1, tick
    e.mod.set_state(pickle.loads(snap))
    e.out = out_snap
    got = _trajectory(e, 300)
    assert d.mod.search.searches == 1
    np.testing.assert_array_equal(got, ref)
    assert_same(e.mod.get_state(), d.mod.get_state())
    # a restore into other memory parameters uses them (a checkpoint branches)
    f = Driver(memory=MemoryParams(**{"lambda": 3.0}))
    f.mod.set_state(pickle.loads(snap))
    assert f.mod.memory.p.lambda_ == 3.0


def assert_same(a, b):
    """Structural equality of plain snapshots (arrays compared exactly, NaN equal to NaN)."""
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            assert_same(a[k], b[k])
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            assert_same(x, y)
    elif isinstance(a, (np.ndarray, float)):
        np.testing.assert_array_equal(a, b)
    else:
        assert a == b


SYSTEM = """
neurosim: 1
name: contextual_test
dt: {dt!r}
plugins: [synthant]
processes:
  arena:
    module: {{type: synthant.arena}}
  test:
    module:
      type: synthant.contextual
      params: {{memory: {{lambda: 3.0}}, search: {{eps: 0.7}}}}
      inputs: {{encounter_id: encounter_id, encounter_size: encounter_size,
               encounter_bearing: encounter_bearing, onset_compass: compass,
               onset_hda_global: hda_global, behaviour: behaviour,
               hda_local: hda_local, hda_global: hda_global,
               contact: contact, odour_on: chemo_on}}
      outputs: {{memory_target: memory_target, memory_on: memory_on,
                vector_target: vector_target, vector_on: vector_on,
                search_target: search_target, search_on: search_on,
                confidence: confidence, answer: answer}}
    groups:
      encounter_id: {{shape: [1, 24]}}
      encounter_size: {{shape: [1, 24]}}
      encounter_bearing: {{shape: [{sectors}, 24]}}
      behaviour: {{shape: [6, 1]}}
      hda_local: {{shape: [8, 1]}}
      hda_global: {{shape: [8, 1]}}
      compass: {{shape: [8, 1]}}
      contact: {{shape: 2}}
      chemo_on: {{shape: 1}}
      memory_target: {{shape: [8, 1]}}
      memory_on: {{shape: 1}}
      vector_target: {{shape: [8, 1]}}
      vector_on: {{shape: 1}}
      search_target: {{shape: [8, 1]}}
      search_on: {{shape: 1}}
      confidence: {{shape: 1}}
      answer: {{shape: [36, 20]}}
"""


def test_builds_in_a_yaml_system_with_checked_port_sizes():
    sim = Simulator(build(neurosim.loads(SYSTEM.format(dt=DT, sectors=36))))
    mod = sim.built.modules["test"].module
    sim.run(5)
    # the YAML's parameters (not the defaults, 2.0 and 0.6) reached the built module
    assert (mod.memory.p.lambda_, mod.search.params.eps) == (3.0, 0.7)
    assert mod.recordables()["mode"][0] == 0.0
    with pytest.raises(BuildError, match="bearing"):
        build(neurosim.loads(SYSTEM.format(dt=DT, sectors=35)))


def test_named_landmarks_are_the_recorded_columns():
    d = Driver(landmarks={"A": 18.0, "B": 15.0 * LM})
    assert d.mod.episode_recordables()["reliability"] == (2,)
    assert d.mod.dataset_attrs()["reliability"] == {"landmark_ids": ["A", "B"]}
    row = d.first_run()["reliability"]
    assert np.isnan(row[0]) and row[1] == 1.0  # A (channel 1) never met, B is channel LM
    assert d.events("encounter")[0]["label"] == "B"
    with pytest.raises(ValueError, match="share an identity channel"):
        Driver(landmarks={"A": 15.0, "B": 17.0})


def test_a_missing_landmark_during_a_search_updates_its_con():
    d = Driver()
    d.start()
    d.step((0.0, 0.0))
    d.pass_landmark((1.0, 0.0), math.pi / 2, 0.3, 0.0)  # LM at (1, 0.3)
    d.pass_landmark((1.6, 0.0), math.pi / 2, 0.3, 0.0, ident=LM + 6)  # another at (1.6, 0.3)
    d.step((2.5, 1.0), feeder=True)
    d.end()
    d.start()
    for x in np.linspace(0.5, 2.2, 69):  # passes both at 0.1 m, perceives neither
        d.step((x, 0.2), 0.0)
    assert [m["id"] for m in d.events("missing")] == [LM, LM + 6]
    assert len(d.events("search")) == 1  # no nested search: the second only updates con
    events = d.mod.search.events  # both enter the search's con
    assert [k for k, _ in events] == [LM, LM + 6]
    assert [r for _, r in events] == pytest.approx([math.exp(-2.0)] * 2)
