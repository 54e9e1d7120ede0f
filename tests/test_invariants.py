"""Property tests of the engine (Hypothesis)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import neurosim
from neurosim.build import build
from neurosim.simulator import Simulator

pytestmark = pytest.mark.usefixtures("backend")  # every test on both backends

BASE = """
neurosim: 1
seed: {seed}
processes:
  p:
    groups:
      src: {{shape: [{w}, {h}], neuron: {{type: random_spike, probability: {p}}}}}
      dst: {{shape: [{w2}, 1], neuron: {{type: linear_threshold, persistence: 0.5}}}}
connections:
  - {{source: src, target: dst, pattern: {{type: mapped, mode: all}},
     delay: {{type: random, max: 2}}, synapse: {{type: fixed, weight: 0.4}}}}
{extra}
"""


def _run(text, ticks=20):
    sim = Simulator(build(neurosim.loads(text)))
    sim.run(ticks)
    return sim.built.groups["dst"].states


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 5), st.integers(1, 3), st.integers(1, 6),
       st.floats(0.1, 1.0))
def test_zero_weight_connection_is_no_connection(seed, w, h, w2, p):
    kw = dict(seed=seed, w=w, h=h, w2=w2, p=p)
    plain = _run(BASE.format(extra="", **kw))
    zero = _run(BASE.format(extra="  - {source: src, target: dst, kind: inhibitory, "
                            "synapse: {type: fixed, weight: 0.0}}", **kw))
    for s in ("vm", "act"):
        np.testing.assert_array_equal(plain[s], zero[s])


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 5), st.integers(1, 3), st.integers(1, 6),
       st.floats(0.1, 1.0))
def test_round_trip_dump_load_same_spec_same_result(seed, w, h, w2, p):
    text = BASE.format(extra="", seed=seed, w=w, h=h, w2=w2, p=p)
    spec = neurosim.loads(text)
    again = neurosim.loads(neurosim.dump(spec))
    assert again.model_dump() == spec.model_dump()
    a = Simulator(build(spec))
    b = Simulator(build(again))
    a.run(10)
    b.run(10)
    np.testing.assert_array_equal(a.built.pool, b.built.pool)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.0, 1.0), st.floats(-2, 2), st.floats(0.0, 1.0))
def test_sigmoid_and_clip_ranges_hold_in_a_network(seed, pers, weight, mid):
    text = f"""
neurosim: 1
seed: {seed}
processes:
  p:
    groups:
      n: {{shape: 8, neuron: {{type: random_spike, probability: 0.5}}}}
      s: {{shape: 8, neuron: {{type: sigmoid, persistence: {pers}, midpoint: {mid}}}}}
      c: {{shape: 8, neuron: {{type: linear_threshold, clip: true, vm_min: -0.5, vm_max: 0.7,
           persistence: {pers}}}}}
connections:
  - {{source: n, target: s, synapse: {{type: fixed, weight: {weight}}}}}
  - {{source: s, target: c, synapse: {{type: fixed, weight: {weight}}}}}
  - {{source: c, target: c, kind: inhibitory, synapse: {{type: fixed, weight: {weight}}}}}
"""
    sim = Simulator(build(neurosim.loads(text)))
    for _ in range(15):
        sim.run(1)
        g = sim.built.groups
        assert np.all((g["s"].states["act"] >= 0) & (g["s"].states["act"] <= 1))
        vm = g["c"].states["vm"]
        assert np.all((vm >= -0.5) & (vm <= 0.7))
