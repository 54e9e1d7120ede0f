"""The fused build: batched groups and fused linear propagation change no bit of the result."""

import numpy as np
import pytest

import neurosim
import tests._modules  # noqa: F401  (registers test.echo)
from neurosim.build import build
from neurosim.errors import ConfigError, SimulationError
from neurosim.schedule import flat
from neurosim.simulator import Simulator

pytestmark = pytest.mark.usefixtures("backend")  # every test on both backends

# Several same-typed groups with identical params (batched), same type with other params or
# another schedule (not batched together), random groups (own streams), processes with
# every/offset, per-synapse delays, stimuli, two modules feeding one group, hebbian learning
# interleaved by name with linear connections into the same target, and episode resets.
MIXED = """
neurosim: 1
seed: 3
episodes: {count: 3, timeout: 13}
processes:
  io:
    module: {type: test.echo, params: {size: 3, gain: 0.5}, inputs: {x: src1}, outputs: {y: fed}}
    groups:
      src1: {shape: 3, neuron: {type: random_spike, probability: 0.6}}
      src2: {shape: 3, neuron: {type: random_spike, probability: 0.6}}
      fed: {shape: 3, neuron: {type: linear_threshold, persistence: 0.5}, reset: episode}
  io2:
    module: {type: test.echo, params: {size: 3, gain: -0.25}, inputs: {x: src2}, outputs: {y: fed}}
  fast:
    groups:
      a: {shape: [2, 2], neuron: {type: linear_threshold, persistence: 0.5}}
      b: {shape: 3, neuron: {type: linear_threshold, persistence: 0.5}}
      c: {shape: 2, neuron: {type: linear_threshold, persistence: 0.5}, reset: episode}
      noisy: {shape: 2, neuron: {type: linear_threshold, persistence: 0.5, probability: 0.8}}
      s1: {shape: 2, neuron: {type: sigmoid, slope: 2.0, persistence: 0.2}}
      s2: {shape: 3, neuron: {type: sigmoid, slope: 2.0, persistence: 0.2}}
      bl: {shape: 2}
  slow:
    every: 3
    offset: 1
    groups:
      d: {shape: 2, neuron: {type: linear_threshold, persistence: 0.5}}
      e: {shape: 3, neuron: {type: linear_threshold, persistence: 0.5}}
      f: {shape: 2, neuron: {type: integrate_fire, threshold: 0.3, reset: 0.2, persistence: 0.9}}
  slower:
    every: 2
    groups:
      g: {shape: 2, neuron: {type: integrate_fire, threshold: 0.3, reset: 0.2, persistence: 0.9}}
      h: {shape: 2, neuron: {type: integrate_fire, threshold: 0.3, reset: 0.2, persistence: 0.9}}
connections:
  - {name: src1_a, source: src1, target: a, delay: {type: random, max: 3},
     attenuation: {type: random, max: 0.5}, synapse: {type: fixed, weight: 0.7}}
  - {name: src2_b, source: src2, target: b, arborization: {type: random, count: 2},
     delay: {type: block, min: 0, max: 2, width: 1}, synapse: {type: fixed, weight: 0.4}}
  - {name: a_b, source: a, target: b, kind: inhibitory, synapse: {type: fixed, weight: 0.3}}
  - {name: b_c, source: b, target: c, synapse: {type: fixed, weight: 0.9}}
  - {name: c_d, source: c, target: d, delay: {type: uniform, value: 2}}
  - {name: d_e, source: d, target: e, synapse: {type: fixed, weight: 0.6}}
  - {name: e_f, source: e, target: f, delay: {type: uniform, value: 1}}
  - {name: noisy_s1, source: noisy, target: s1, synapse: {type: fixed, weight: 1.3}}
  - {name: s1_s2, source: s1, target: s2, kind: inhibitory, synapse: {type: fixed, weight: 0.2}}
  - {name: a_bl, source: a, target: bl, kind: modulatory}
  - {name: g1_lin, source: a, target: g, synapse: {type: fixed, weight: 0.25}}
  - {name: g2_heb, source: fed, target: g, synapse: {type: hebbian, learning_rate: 0.05,
     w_max: 1.0, w_init: 0.1}, delay: {type: block, min: 0, max: 2, width: 2}}
  - {name: g3_lin, source: b, target: g, synapse: {type: fixed, weight: 0.15}}
  - {name: h_lin, source: g, target: h, delay: {type: uniform, value: 1}}
  - {name: fed_f, source: fed, target: f, synapse: {type: fixed, weight: 0.5}}
stimuli:
  - {group: a, mode: clamp, values: [1.0, 0.5, 0.25, 2.0], from_tick: 2, to_tick: 4}
  - {group: s2, mode: add, values: 0.5, from_tick: 0, every: 3}
  - {group: d, mode: multiply, values: [2.0, -1.0], from_tick: 5}
"""


def sim_of(text: str, **kw) -> Simulator:
    return Simulator(build(neurosim.loads(text), **kw))


def snapshot(sim: Simulator) -> dict:
    out = {f"{n}.{s}": a.copy() for n, g in sim.built.groups.items() for s, a in g.states.items()}
    out.update({f"{n}.{s}": a.copy() for n, c in sim.built.connections.items()
                for s, a in c.states.items()})
    return out


def test_mixed_system_is_batched_and_fused():
    b = build(neurosim.loads(MIXED))
    batches = {tuple(g.name for g in bt.groups) for bt in b.batches}
    # across processes of one schedule; bl (default params) sorts between b and c
    assert {("a", "b", "c", "fed"), ("d", "e"), ("g", "h"), ("s1", "s2")} <= batches
    for alone in ("src1", "src2", "noisy", "f", "bl"):  # random, other params, schedule
        assert (alone,) in batches
    assert len(b.batches) == 9
    # so the fused layout is not the unfused one (which is by name within a schedule)
    assert b.layout != build(neurosim.loads(MIXED), fuse=False).layout
    # g2_heb sorts between g1_lin and g3_lin into g: two fused phases around it
    kinds = [type(x).__name__ for x in b.propagation]
    assert kinds.count("Connection") == 1
    assert all(x.fused for x in b.propagation if type(x).__name__ == "LinearBlock")
    names = [op.name for op in flat(Simulator(b).ops[0]) if op.phase == "connections"]
    assert names.index("PropagateConnection(g2_heb)") not in (0, len(names) - 1)


def test_batched_equals_unbatched_bit_for_bit():
    fused, plain = sim_of(MIXED), sim_of(MIXED, fuse=False)
    assert len(plain.built.batches) == len(plain.built.groups)
    assert not any(x.fused for x in plain.built.propagation if hasattr(x, "fused"))
    for t in range(45):
        sf, sp_ = fused.run(1), plain.run(1)
        assert sf == sp_, t
        a, b = snapshot(fused), snapshot(plain)
        for k in a:
            np.testing.assert_array_equal(a[k], b[k], err_msg=f"{k} at tick {t}")
        if sf == "episodes":
            break
    assert fused.episodes == plain.episodes and len(fused.episodes) == 3
    assert fused.tick == plain.tick == 39


def test_fused_propagation_equals_unfused():
    """One connection phase from random activity: every group's ring rows are identical."""
    rng = np.random.default_rng(0)
    sims = sim_of(MIXED), sim_of(MIXED, fuse=False)
    acts = {n: rng.normal(size=g.size) for n, g in sims[0].built.groups.items()}
    rings = []
    for sim in sims:
        for n, g in sim.built.groups.items():
            g.states["act"][:] = acts[n]
        for t in range(4):  # every slot of the ring gets written
            for op in sim.ops[0]:
                if op.phase == "connections":
                    op.step(t)
        rings.append({n: sim.built.rings[:, :, g.cells] for n, g in sim.built.groups.items()})
    assert any(r.any() for r in rings[0].values())
    for n in rings[0]:
        np.testing.assert_allclose(rings[0][n], rings[1][n], rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(rings[0][n], rings[1][n])  # the same order of sums


def test_states_are_contiguous_views_of_the_pool():
    b = build(neurosim.loads(MIXED))
    n = b.n_cells
    assert n == sum(g.size for g in b.groups.values())
    assert np.shares_memory(b.act, b.pool) and b.act.flags.c_contiguous
    for bt in b.batches:
        for s, arr in bt.states.items():
            assert arr.flags.c_contiguous and np.shares_memory(arr, b.pool)
            for g in bt.groups:
                view = g.states[s]
                assert np.shares_memory(view, arr) and view.size == g.size
    for g in b.groups.values():
        assert list(g.states) == list(g.spec.neuron_type.cls.all_states())
        np.testing.assert_array_equal(b.act[g.cells], g.states["act"])
        assert np.shares_memory(b.act[g.cells], g.states["act"])
        assert np.shares_memory(b.inputs[0, g.cells], g.states["exc_in"])


def test_schedule_lists_fused_operations():
    ops = {k: [op.name for op in flat(due)] for k, due in sim_of(MIXED).schedule()}
    assert "IntegrateGroups(linear_threshold: a, b, c, fed)" in ops[0]
    assert "IntegrateGroups(integrate_fire: g, h)" in ops[0]
    assert "IntegrateGroups(linear_threshold: d, e)" not in ops[0]
    assert "IntegrateGroups(linear_threshold: d, e)" in ops[1]
    assert ops[0][0].startswith("ReadInputs(")
    assert any(o.startswith("PropagateLinear(delay 0: ") for o in ops[0])


SKIP = """
neurosim: 1
processes:
  fast:
    groups:
      a: {shape: 1, neuron: {type: random_spike, probability: 1.0}}
  slow:
    every: 3
    offset: 1
    groups:
      b: {shape: 1}
connections:
  - {source: a, target: b, delay: {type: uniform, value: DELAY}}
"""


@pytest.mark.parametrize("fuse", [True, False])
@pytest.mark.parametrize("delay", [0, 1, 2, 4])
def test_inputs_for_a_skipped_tick_are_dropped(delay, fuse):
    sim = sim_of(SKIP.replace("DELAY", str(delay)), fuse=fuse)
    seen = []
    for _ in range(14):
        sim.run(1)
        seen.append(float(sim.built.groups["b"].states["exc_in"][0]))
    # b updates at ticks 1, 4, 7, ... and keeps its inputs in between; a's constant 1 first
    # arrives at tick 1 + delay, one tick's worth per due tick
    expect, last = [], 0.0
    for t in range(14):
        if t % 3 == 1:
            last = 1.0 if t >= 1 + delay else 0.0
        expect.append(last)
    assert seen == expect


RESET = """
neurosim: 1
episodes: {count: 2, timeout: 5}
processes:
  p:
    groups:
      a: {shape: 1, neuron: {type: random_spike, probability: 1.0}}
      b: {shape: 1, reset: episode}
      keep: {shape: 1}
connections:
  - {source: a, target: b, delay: {type: uniform, value: 2}}
  - {source: a, target: keep, delay: {type: uniform, value: 2}}
"""


def test_episode_reset_drops_the_pending_inputs_of_marked_groups_only():
    sim = sim_of(RESET)
    b, keep = [], []
    for _ in range(9):
        sim.run(1)
        b.append(float(sim.built.groups["b"].states["exc_in"][0]))
        keep.append(float(sim.built.groups["keep"].states["exc_in"][0]))
    # episode 0 is ticks 0-4 and ends by zeroing b; what a sent to b at ticks 2-4 (due at
    # ticks 5-7) is dropped with it
    assert b == [0, 0, 0, 1, 0, 0, 0, 0, 1]
    assert keep == [0, 0, 0, 1, 1, 1, 1, 1, 1]


SHUNT = """
neurosim: 1
processes:
  p:
    groups:
      one: {shape: 2, neuron: {type: random_spike, probability: 1.0}}
      p1: {shape: 2, neuron: pyramidal_apical_shunt}
      p2: {shape: 2, neuron: pyramidal_apical_shunt}
      p3: {shape: 2, neuron: pyramidal_apical_shunt}
connections:
  - {source: one, target: p2, kind: modulatory, weights: [[0, 0], [0, 1]]}
"""


@pytest.mark.parametrize("fuse", [True, False])
def test_error_in_a_batch_names_the_group_and_its_cell(fuse):
    sim = sim_of(SHUNT, fuse=fuse)
    assert len(sim.built.batches) == (2 if fuse else 4)
    with pytest.raises(SimulationError, match=r"^group 'p2': .*cell\(s\) \[1\] at tick 1$"):
        sim.run(3)


def test_checkpoint_of_another_layout_is_refused():
    plain = sim_of(MIXED, fuse=False)
    plain.run(3)
    st = plain.state()
    fused = sim_of(MIXED)
    assert st["pool"].shape == fused.built.pool.shape
    with pytest.raises(ConfigError, match="does not match"):
        fused.set_state(st)
    again = sim_of(MIXED, fuse=False)
    again.set_state(st)
    plain.run(10)
    again.run(10)
    np.testing.assert_array_equal(again.built.pool, plain.built.pool)
