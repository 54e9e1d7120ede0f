"""Tick semantics, delays, schedule, episodes, determinism and checkpoints (docs/design.md §3)."""

import subprocess
import sys

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import neurosim
import tests._modules  # noqa: F401  (registers test.echo)
from neurosim.build import build
from neurosim.errors import SimulationError
from neurosim.schedule import flat
from neurosim.simulator import Simulator

pytestmark = pytest.mark.usefixtures("backend")  # every test on both backends


def sim_of(text: str, **kw) -> Simulator:
    return Simulator(build(neurosim.loads(text), **kw))


def trace(sim: Simulator, ticks: int, groups) -> dict:
    out = {g: [] for g in groups}
    for _ in range(ticks):
        sim.run(1)
        for g in groups:
            out[g].append(sim.built.groups[g].states["act"].copy())
    return {g: np.array(v) for g, v in out.items()}


TWO = """
neurosim: 1
processes:
  p:
    groups:
      a: {shape: 2}
      b: {shape: 2, neuron: {type: linear_threshold, persistence: 0.5}}
connections:
  - {source: a, target: b, kind: KIND, pattern: one_to_one,
     synapse: {type: fixed, weight: 0.5}, delay: {type: uniform, value: DELAY}}
stimuli:
  - {group: a, mode: clamp, values: [1.0, 2.0], from_tick: 0, to_tick: 0}
"""


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_one_hop_latency_is_one_tick_plus_delay(delay):
    sim = sim_of(TWO.replace("KIND", "excitatory").replace("DELAY", str(delay)))
    b = trace(sim, 8, ["b"])["b"]
    arrive = 1 + delay
    assert np.all(b[:arrive] == 0)
    # v = 0.5 v + 0.5 x: the pulse arrives at tick 1+d, then decays by persistence 0.5
    for k in range(arrive, 8):
        np.testing.assert_allclose(b[k], np.array([0.5, 1.0]) * 0.5 ** (k - arrive))


def test_inhibitory_subtracts_and_threshold_silences():
    text = TWO.replace("KIND", "inhibitory").replace("DELAY", "0")
    text = text.replace("{shape: 2, neuron: {type: linear_threshold, persistence: 0.5}}",
                        "{shape: 2, neuron: {type: linear_threshold, threshold: -10}}")
    sim = sim_of(text)
    sim.run(2)
    np.testing.assert_allclose(sim.built.groups["b"].states["vm"], [-0.5, -1.0])
    np.testing.assert_allclose(sim.built.groups["b"].states["act"], [-0.5, -1.0])


MOD = """
neurosim: 1
processes:
  io:
    module: {type: test.echo, params: {size: 2, gain: 2.0}, inputs: {x: a}, outputs: {y: b}}
    groups:
      a: {shape: 2}
      b: {shape: 2}
stimuli:
  - {group: a, mode: clamp, values: [1.0, 3.0], from_tick: 0, to_tick: 0}
"""


def test_module_reads_same_tick_and_writes_next_tick():
    b = trace(sim_of(MOD), 3, ["b"])["b"]
    np.testing.assert_allclose(b, [[0, 0], [2, 6], [0, 0]])


def test_port_size_mismatch_is_a_build_error():
    with pytest.raises(neurosim.ConfigError, match="port 'x' .* has 3 cells but group 'a' has 2"):
        sim_of(MOD.replace("size: 2,", "size: 3,"))


def test_unknown_port_is_an_error_with_hint():
    with pytest.raises(neurosim.ConfigError, match="did you mean 'x'"):
        sim_of(MOD.replace("inputs: {x: a}", "inputs: {xx: a}"))


def test_process_every_and_offset():
    text = """
neurosim: 1
processes:
  slow:
    every: 3
    offset: 1
    groups:
      c: {shape: 1, neuron: {type: random_spike, probability: 1.0}}
"""
    sim = sim_of(text)
    seen = []
    for _ in range(7):
        sim.run(1)
        seen.append(float(sim.built.groups["c"].states["act"][0]))
    assert seen == [0, 1, 1, 1, 1, 1, 1]
    due = [k for k, ops in sim.schedule()
           if any(o.name == "IntegrateGroup(c)" for o in flat(ops))]
    assert due == [1]


EPI = """
neurosim: 1
episodes: {count: 3, timeout: 7}
processes:
  io:
    module: {type: test.echo, params: {size: 1, period: PERIOD}, inputs: {x: a}, outputs: {y: b}}
    groups:
      a: {shape: 1, neuron: {type: random_spike, probability: 1.0}}
      b: {shape: 1, neuron: {type: linear_threshold, persistence: 1.0}, reset: episode}
"""


def test_episodes_end_by_module_and_timeout_and_reset():
    sim = sim_of(EPI.replace("PERIOD", "5"))
    status = sim.run(100)
    assert status == "episodes"
    # the echo asks at ticks 4, 9, 14 (t + 1 divisible by 5): the next tick closes the episode
    assert [(e[1], e[2], e[3]) for e in sim.episodes] == [(0, 5, "goal"), (6, 10, "goal"),
                                                          (11, 15, "goal")]
    assert sim.built.modules["io"].module.started == [0, 1, 2]
    sim = sim_of(EPI.replace("PERIOD", "null"))
    sim.run(100)
    assert [e[3] for e in sim.episodes] == ["timeout"] * 3
    assert [e[2] - e[1] + 1 for e in sim.episodes] == [7, 7, 7]


def test_reset_episode_zeroes_marked_groups_only():
    text = EPI.replace("PERIOD", "5") + (
        "      keep: {shape: 1, neuron: {type: linear_threshold, persistence: 1.0}}\n"
        "connections:\n  - {source: a, target: b}\n  - {source: a, target: keep}\n")
    sim = sim_of(text)
    sim.run(5)  # ticks 1-4: b integrates a (1) and the module's echo of a (1); keep only a
    assert sim.built.groups["b"].states["vm"][0] == 8.0
    assert sim.built.groups["keep"].states["vm"][0] == 4.0
    sim.run(1)  # tick 5 closes the episode: b (reset: episode) is zeroed, keep is not
    assert sim.built.groups["b"].states["vm"][0] == 0.0
    assert sim.built.groups["keep"].states["vm"][0] == 5.0


def test_nan_stops_the_run_naming_group_state_tick():
    with pytest.raises(SimulationError, match=r"group 'b', state 'exc_in', cell 0, at tick 4"):
        sim_of(MOD.replace("gain: 2.0", "gain: 2.0, nan_at: 3")).run(10)


RANDOM_SYSTEM = """
neurosim: 1
seed: 5
processes:
  p:
    groups:
      noise: {shape: [4, 3], neuron: {type: random_spike, probability: 0.4}}
      hidden: {shape: [3, 3], neuron: {type: linear_threshold, persistence: 0.7, probability: 0.8}}
      out: {shape: [2, 1], neuron: {type: sigmoid, persistence: 0.3}}
connections:
  - {source: noise, target: hidden, pattern: {type: mapped, mode: all},
     arborization: {type: random, count: 3}, delay: {type: random, max: 3},
     synapse: {type: fixed, weight: 0.3}}
  - {source: hidden, target: hidden, kind: inhibitory,
     arborization: {type: rect, width: 3, height: 3}, pattern: one_to_one,
     attenuation: {type: gaussian, sigma: 1.0}, synapse: {type: fixed, weight: 0.1}}
  - {source: hidden, target: out, synapse: {type: hebbian, learning_rate: 0.05, w_max: 1.0},
     delay: {type: block, min: 0, max: 2, width: 2}}
  - {source: noise, target: out, synapse: {type: fixed, weight: 0.05}}
"""


def _final(sim, ticks=40):
    sim.run(ticks)
    return sim.built.pool.copy(), {n: c.states.get("weight") for n, c in
                                   sim.built.connections.items()}


def _shuffled(text: str, perm_groups, perm_conns) -> str:
    head, rest = text.split("      noise:", 1)
    groups_block, conns = ("      noise:" + rest).split("connections:\n", 1)
    glines = groups_block.strip("\n").split("\n")
    clines = conns.strip("\n").split("\n  - ")
    clines = [c if c.startswith("  - ") else "  - " + c for c in clines]
    glines = [glines[i] for i in perm_groups]
    clines = [clines[i] for i in perm_conns]
    return head + "\n".join(glines) + "\nconnections:\n" + "\n".join(clines) + "\n"


@settings(max_examples=12, deadline=None)
@given(st.permutations(range(3)), st.permutations(range(4)))
def test_result_independent_of_written_order(pg, pc):
    ref_pool, ref_w = _final(sim_of(RANDOM_SYSTEM))
    sim = sim_of(_shuffled(RANDOM_SYSTEM, pg, pc))
    pool, w = _final(sim)
    by_name = {n: sim.built.groups[n] for n in sim.built.groups}
    ref = sim_of(RANDOM_SYSTEM)
    _final(ref)
    for n, g in ref.built.groups.items():
        for s, arr in g.states.items():
            np.testing.assert_array_equal(arr, by_name[n].states[s])
    for n in ref_w:
        if ref_w[n] is not None:
            np.testing.assert_array_equal(ref_w[n], w[n])


def test_same_seed_same_result_other_seed_differs():
    a, _ = _final(sim_of(RANDOM_SYSTEM))
    b, _ = _final(sim_of(RANDOM_SYSTEM))
    c, _ = _final(sim_of(RANDOM_SYSTEM, seed=6))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_linear_fast_path_equals_per_synapse_reference():
    """CSR-per-delay propagation equals a slow loop over synapses with a delay history."""
    sim = sim_of(RANDOM_SYSTEM)
    b = sim.built
    conns = [c for c in b.connections.values() if c.spec.component("synapse").cls.linear]
    hist = {c.name: [] for c in conns}
    for _t in range(30):
        expected = {}
        for c in conns:
            tgt = np.zeros(c.target.size)
            h = hist[c.name]
            for s in range(c.n):
                lag = c.delay[s] + 1  # the source act of tick t-1-d reaches tick t
                if len(h) >= lag:
                    tgt[c.post[s]] += c.weight0[s] * c.gain[s] * h[-lag][c.pre[s]]
            expected[(c.name, c.target.name, c.kind)] = tgt
        sim.run(1)
        totals = {}
        for (_name, tname, kind), v in expected.items():
            totals[(tname, kind)] = totals.get((tname, kind), 0) + v
        for c in b.connections.values():
            if not c.spec.component("synapse").cls.linear:
                totals.pop((c.target.name, c.kind), None)  # hebbian mixes in; skip those
        for (tname, kind), v in totals.items():
            key = ("exc_in", "inh_in", "mod_in")[kind]
            g = b.groups[tname]
            raw = g.states[key]
            gain = getattr(g.spec.neuron_type.params, ("exc_gain", "inh_gain", "x")[kind], 1.0)
            np.testing.assert_allclose(raw, gain * v, rtol=1e-12, atol=1e-12)
        for c in conns:
            hist[c.name].append(c.source.states["act"].copy())


def test_checkpoint_round_trip_continues_bit_identically(tmp_path):
    text = RANDOM_SYSTEM
    sim = sim_of(text)
    sim.run(25)
    sim.save(tmp_path / "c.pkl")
    sim.run(25)
    ref = sim.built.pool.copy()
    again = sim_of(text)
    again.restore(tmp_path / "c.pkl")
    assert again.tick == 25
    again.run(25)
    np.testing.assert_array_equal(again.built.pool, ref)


def test_checkpoint_with_module_and_episodes(tmp_path):
    text = EPI.replace("PERIOD", "4").replace("count: 3", "count: 10")
    sim = sim_of(text)
    sim.run(9)
    sim.save(tmp_path / "m.pkl")
    sim.run(12)
    ref = (sim.built.pool.copy(), sim.built.modules["io"].module.noise.copy(), list(sim.episodes))
    again = sim_of(text)
    again.restore(tmp_path / "m.pkl")
    again.run(12)
    np.testing.assert_array_equal(again.built.pool, ref[0])
    np.testing.assert_array_equal(again.built.modules["io"].module.noise, ref[1])
    assert again.episodes == ref[2]


def test_bit_identical_trace_in_another_process(root, tmp_path):
    outs = []
    for k in range(2):
        out = tmp_path / f"t{k}.h5"
        subprocess.run([sys.executable, "-m", "neurosim", "run",
                        str(root / "systems/examples/wta_ring.yaml"), "-o", str(out),
                        "--quiet", "--set", "processes.ring.groups.input.neuron.probability=0.7"],
                       check=True, env={"PYTHONHASHSEED": str(k), "PATH": "/usr/bin:/bin"},
                       cwd=root)
        outs.append(out)
    with h5py.File(outs[0]) as a, h5py.File(outs[1]) as b:
        for name in ("groups/ring/act", "groups/ring/vm", "ticks"):
            np.testing.assert_array_equal(a[name][()], b[name][()])


def test_module_input_with_only_inhibitory_connections_does_not_accumulate():
    text = MOD.replace("stimuli:", """connections:
  - {source: a, target: b, kind: inhibitory, synapse: {type: fixed, weight: 0.0}}
stimuli:""").replace("to_tick: 0}", "to_tick: 5}")
    b = trace(sim_of(text), 5, ["b"])["b"]
    np.testing.assert_allclose(b[1:], [[2, 6]] * 4)


def test_a_run_stopped_after_its_last_episode_continues_into_the_next(tmp_path):
    """Branching at an episode boundary: 2 episodes, checkpoint, restore with count 4."""
    text = EPI.replace("PERIOD", "5").replace("count: 3", "count: 4")
    ref = sim_of(text)
    ref.run(100)
    first = sim_of(text.replace("count: 4", "count: 2"))
    assert first.run(100) == "episodes"
    first.save(tmp_path / "e2.pkl")
    again = sim_of(text)
    again.restore(tmp_path / "e2.pkl")
    again.run(100)
    assert again.episodes == ref.episodes
    # the next episode was started (module told, episode state reset) exactly once
    assert again.built.modules["io"].module.started[-2:] == [2, 3]
    np.testing.assert_array_equal(again.built.pool, ref.built.pool)
