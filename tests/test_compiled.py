"""The compiled backend against the numpy reference: the same bits, the same errors."""

import subprocess
import sys

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import neurosim
from neurosim.build import build
from neurosim.cli import main
from neurosim.errors import ConfigError, SimulationError
from neurosim.runner import run
from neurosim.simulator import Simulator

pytest.importorskip("numba")

NEURONS = {
    "lt": "{{type: linear_threshold, persistence: {prs}, threshold: {th}, probability: {p}, "
          "exc_gain: {ge}, inh_gain: {gi}, clip: {clip}, vm_min: -0.3, vm_max: 0.8}}",
    "if": "{{type: integrate_fire, persistence: {prs}, threshold: {th}, probability: {p}, "
          "reset: 0.5, spike_amplitude: {amp}, documented_spike: {clip}}}",
    "rs": "{{type: random_spike, probability: {p}, spike_amplitude: {amp}}}",
    "sig": "{{type: sigmoid, persistence: {prs}, midpoint: {th}, slope: 2.0}}",
}


@st.composite
def systems(draw):
    """A random module-free system of the built-in types, delays, stimuli and schedules."""
    n_groups = draw(st.integers(2, 5))
    lines = ["neurosim: 1", f"seed: {draw(st.integers(0, 1000))}", "processes:"]
    names = []
    for pi in range(draw(st.integers(1, 2))):
        every = draw(st.sampled_from([1, 1, 2, 3]))
        offset = draw(st.integers(0, every - 1))
        lines += [f"  p{pi}:", f"    every: {every}", f"    offset: {offset}", "    groups:"]
        for gi in range(n_groups):
            kind = draw(st.sampled_from(sorted(NEURONS)))
            neuron = NEURONS[kind].format(
                prs=draw(st.sampled_from([0.0, 0.5, 1.0])), th=draw(st.sampled_from([0.0, 0.2])),
                p=draw(st.sampled_from([1.0, 0.0, 0.4])), ge=draw(st.sampled_from([1.0, 1.5])),
                gi=draw(st.sampled_from([1.0, 0.7])), clip=draw(st.booleans()),
                amp=draw(st.sampled_from([1.0, 0.0, 2.0])))
            name = f"g{pi}{gi}"
            names.append(name)
            lines.append(f"      {name}: {{shape: {draw(st.integers(1, 6))}, neuron: {neuron}}}")
    lines.append("connections:")
    for _ in range(draw(st.integers(1, 6))):
        src, tgt = draw(st.sampled_from(names)), draw(st.sampled_from(names))
        kind = draw(st.sampled_from(["excitatory", "inhibitory", "modulatory"]))
        w = draw(st.sampled_from([0.5, -0.3, 1.2]))
        syn = (f"{{type: hebbian, learning_rate: 0.05, w_init: {w}}}" if draw(st.booleans())
               and draw(st.booleans()) else f"{{type: fixed, weight: {w}}}")
        lines.append(f"  - {{source: {src}, target: {tgt}, kind: {kind}, "
                     "pattern: {type: mapped, mode: all}, "
                     f"delay: {{type: random, max: {draw(st.integers(0, 3))}}}, synapse: {syn}}}")
    lines.append("stimuli:")
    clamped = set()
    for _ in range(draw(st.integers(0, 3))):
        group = draw(st.sampled_from(names))
        mode = draw(st.sampled_from(["clamp", "add", "multiply"]))
        if mode == "clamp" and group in clamped:  # two clamps of one group may clash
            mode = "add"
        clamped |= {group} if mode == "clamp" else set()
        first = draw(st.integers(0, 5))
        lines.append(f"  - {{group: {group}, mode: {mode}, "
                     f"values: {draw(st.sampled_from([0.5, 1.0, -0.25]))}, from_tick: {first}, "
                     f"to_tick: {first + draw(st.integers(0, 8))}, "
                     f"every: {draw(st.integers(1, 3))}}}")
    if lines[-1] == "stimuli:":
        lines.pop()
    return "\n".join(lines) + "\n"


def pair(text, **kw):
    spec = neurosim.loads(text)
    return (Simulator(build(spec, backend="numpy", **kw)),
            Simulator(build(spec, backend="compiled", **kw)))


def same_state(a, b):
    np.testing.assert_array_equal(a.built.pool, b.built.pool)
    np.testing.assert_array_equal(a.built.rings, b.built.rings)
    for name, c in a.built.connections.items():
        for s, arr in c.states.items():
            np.testing.assert_array_equal(arr, b.built.connections[name].states[s])


@settings(max_examples=60, deadline=None)
@given(systems(), st.booleans())
def test_random_systems_give_the_same_bits_tick_by_tick(text, fuse):
    a, b = pair(text, fuse=fuse)
    for _ in range(12):
        a.run(1)
        b.run(1)
        same_state(a, b)
    a.run(40)  # many ticks in one call (the stretch, when the system has one)
    b.run(40)
    same_state(a, b)


STRETCH = """
neurosim: 1
seed: 3
processes:
  net:
    groups:
      drive: {shape: 20, neuron: {type: random_spike, probability: 1.0, spike_amplitude: 0.1}}
      pop: {shape: [5, 4], neuron: {type: linear_threshold, persistence: 0.9}}
connections:
  - {name: input, source: drive, target: pop, pattern: one_to_one}
  - name: recurrent
    source: pop
    target: pop
    pattern: one_to_one
    arborization: {type: random, count: 5}
    delay: {type: random, max: 2}
    synapse: {type: fixed, weight: 0.02}
record:
  every: EVERY
  groups: {pop: [act, vm], drive: act}
"""


@pytest.mark.parametrize("every", [1, 3])
def test_a_module_free_system_runs_in_stretches_and_records_the_same_trace(tmp_path, every):
    spec = neurosim.loads(STRETCH.replace("EVERY", str(every)))
    assert build(spec, backend="compiled").stretch is not None
    traces = {}
    for backend in ("numpy", "compiled"):
        out = tmp_path / f"{backend}.h5"
        run(spec.model_copy(update={"backend": backend}), out, ticks=10_000)
        traces[backend] = out
    with h5py.File(traces["numpy"], "r") as x, h5py.File(traces["compiled"], "r") as y:
        assert x["ticks"].shape[0] == -(-10_000 // every)
        for path in ("ticks", "groups/pop/act", "groups/pop/vm", "groups/drive/act"):
            np.testing.assert_array_equal(x[path][()], y[path][()])
        assert y.attrs["backend"] == "compiled" and x.attrs["backend"] == "numpy"


SHUNT = """
neurosim: 1
processes:
  p:
    groups:
      m: {shape: 3, neuron: {type: random_spike, probability: 1.0, spike_amplitude: 0.25}}
      cell: {shape: 3, neuron: {type: pyramidal_apical_shunt}}
connections:
  - {source: m, target: cell, kind: modulatory, pattern: one_to_one,
     synapse: {type: fixed, weight: 1.0}}
"""


@pytest.mark.parametrize("stretch", [True, False])
def test_errors_are_the_numpy_paths_at_the_same_tick(stretch):
    # mod_in reaches 1 at tick 1; with episodes the compiled ticks run one call per segment
    text = SHUNT.replace("spike_amplitude: 0.25", "spike_amplitude: 1.0")
    if not stretch:
        text += "episodes: {count: 1, timeout: 100}\n"
    messages = []
    for backend in ("numpy", "compiled"):
        sim = Simulator(build(neurosim.loads(text), backend=backend))
        assert (sim.built.stretch is not None) == (stretch and backend == "compiled")
        with pytest.raises(SimulationError) as err:
            sim.run(20)
        messages.append((str(err.value), sim.tick))
    assert messages[0] == messages[1]
    assert "mod_in reached 1" in messages[1][0]


def test_the_nan_guard_reports_the_same_cell_and_tick():
    text = """
neurosim: 1
processes:
  p:
    groups:
      a: {shape: 4, neuron: {type: random_spike, probability: 1.0, spike_amplitude: 1.0e300}}
      b: {shape: 4, neuron: {type: linear_threshold, persistence: 1.0}}
connections:
  - {source: a, target: b, synapse: {type: fixed, weight: 1.0e10}}
"""
    messages = []
    for backend in ("numpy", "compiled"):
        sim = Simulator(build(neurosim.loads(text), backend=backend))
        with pytest.raises(SimulationError) as err:
            sim.run(50)
        messages.append(str(err.value))
    assert messages[0] == messages[1] and "non-finite value" in messages[0]


def test_a_checkpoint_continues_on_the_other_backend(tmp_path):
    spec = neurosim.loads(STRETCH.replace("EVERY", "1"))
    a, b = pair(neurosim.dump(spec))
    a.run(37)
    a.save(tmp_path / "c.pkl")
    b.restore(tmp_path / "c.pkl")
    a.run(50)
    b.run(50)
    same_state(a, b)


def test_backend_is_chosen_by_yaml_cli_and_environment(tmp_path, monkeypatch, capsys):
    path = tmp_path / "s.yaml"
    path.write_text(STRETCH.replace("EVERY", "1") + "backend: numpy\n")
    monkeypatch.delenv("NEUROSIM_BACKEND", raising=False)
    assert build(neurosim.load(path)).backend == "numpy"
    assert build(neurosim.load(path), backend="compiled").backend == "compiled"
    monkeypatch.setenv("NEUROSIM_BACKEND", "numpy")
    assert build(neurosim.loads(STRETCH.replace("EVERY", "1"))).backend == "numpy"
    monkeypatch.setenv("NEUROSIM_BACKEND", "fast")
    with pytest.raises(ConfigError, match="unknown backend 'fast'"):
        build(neurosim.loads(STRETCH.replace("EVERY", "1")))
    monkeypatch.delenv("NEUROSIM_BACKEND")
    out = tmp_path / "t.h5"
    assert main(["run", str(path), "--backend", "compiled", "-o", str(out), "-q"]) == 0
    with h5py.File(out, "r") as f:
        assert f.attrs["backend"] == "compiled"
    assert main(["schedule", str(path), "--backend", "compiled"]) == 0
    assert "one call of:" in capsys.readouterr().out


NO_NUMBA = """
import sys
sys.modules["numba"] = None  # numba cannot be imported
from neurosim.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_without_numba_the_numpy_backend_runs_with_a_notice(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(STRETCH.replace("EVERY", "1"))
    env = {"PATH": "/usr/bin:/bin", "NEUROSIM_BACKEND": ""}
    ok = subprocess.run([sys.executable, "-c", NO_NUMBA, "run", str(path), "--no-trace", "-q"],
                        capture_output=True, text=True, env=env)
    assert ok.returncode == 0 and "numba is not installed" in ok.stderr
    bad = subprocess.run([sys.executable, "-c", NO_NUMBA, "validate", str(path),
                          "--backend", "compiled"], capture_output=True, text=True, env=env)
    assert bad.returncode == 2 and "needs numba" in bad.stderr and "Traceback" not in bad.stderr


def test_rows_of_many_lengths_summed_four_at_a_time_give_the_same_bits():
    text = """
neurosim: 1
seed: 5
processes:
  p:
    groups:
      a: {shape: 37, neuron: {type: random_spike, probability: 0.5}}
      b: {shape: 23, neuron: {type: linear_threshold, persistence: 0.5}}
connections:
  - {source: a, target: b, pattern: {type: mapped, mode: all},
     arborization: {type: random, count: 14}, synapse: {type: fixed, weight: 0.1}}
  - {source: b, target: b, pattern: {type: mapped, mode: all}, delay: {type: uniform, value: 1},
     synapse: {type: fixed, weight: -0.01}}
"""
    a, b = pair(text)
    for _ in range(30):
        a.run(1)
        b.run(1)
        same_state(a, b)


def test_large_connections_split_over_threads_give_the_same_bits():
    text = """
neurosim: 1
seed: 2
threads: 2
processes:
  p:
    groups:
      a: {shape: 600, neuron: {type: random_spike, probability: 0.5}}
      b: {shape: 200, neuron: {type: linear_threshold, persistence: 0.5}}
connections:
  - {source: a, target: b, pattern: all_to_all, synapse: {type: fixed, weight: 0.01}}
  - {source: a, target: b, pattern: all_to_all, delay: {type: random, max: 1},
     synapse: {type: hebbian, learning_rate: 0.001}}
"""
    a, b = pair(text)
    code = b.built.program.code_a
    assert code[code[:, 0] == 30][:, 8].sum() >= 2  # the linear one and a learning delay
    for _ in range(5):
        a.run(1)
        b.run(1)
        same_state(a, b)
