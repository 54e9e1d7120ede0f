"""The command line: outputs untouched by bad input, exit codes, schedule, weights files,
checkpoints through the CLI, plugins."""

import h5py
import numpy as np
import pytest

import neurosim
import tests._modules  # noqa: F401  (registers test.echo)
from neurosim.build import build
from neurosim.cli import main
from neurosim.plugins import available

pytestmark = pytest.mark.usefixtures("backend")  # every test on both backends

GOOD = """
neurosim: 1
name: cli
ticks: 20
processes:
  p:
    groups:
      a: {shape: 3, neuron: {type: random_spike, probability: 0.5}}
      b: {shape: 2, neuron: {type: linear_threshold, persistence: 0.5}}
connections:
  - {name: ab, source: a, target: b, weights: WEIGHTS}
record:
  groups: {b: [act, vm]}
"""


def test_bad_config_leaves_an_existing_trace_untouched(write, tmp_path, capsys):
    out = tmp_path / "trace.h5"
    good = write(GOOD.replace("WEIGHTS", "0.5"), "good.yaml")
    assert main(["run", str(good), "-o", str(out), "--quiet"]) == 0
    before = out.read_bytes()
    bad = write(GOOD.replace("WEIGHTS", "[[1, 2], [3, 4]]"), "bad.yaml")  # shape mismatch
    assert main(["run", str(bad), "-o", str(out), "--quiet"]) == 2
    assert "weights have shape [2, 2]" in capsys.readouterr().err
    assert out.read_bytes() == before


def test_failure_during_the_run_exits_1_and_keeps_the_rows(write, tmp_path, capsys):
    text = """
neurosim: 1
ticks: 50
processes:
  io:
    module: {type: test.echo, params: {size: 1, nan_at: 30}, inputs: {x: a}, outputs: {y: b}}
    groups:
      a: {shape: 1, neuron: {type: random_spike, probability: 1.0}}
      b: {shape: 1}
record:
  groups: {b: [act]}
"""
    out = tmp_path / "nan.h5"
    assert main(["run", str(write(text)), "-o", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "group 'b', state 'exc_in'" in err and "at tick 31" in err
    assert "Traceback" not in err
    with h5py.File(out, "r") as f:
        assert f.attrs["status"] == "failed"
        assert list(f["ticks"][()]) == list(range(31))


def test_usage_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as e:
        main(["run"])
    assert e.value.code == 2
    assert main(["inspect", "/nonexistent/trace.h5"]) == 2


def test_schedule_lists_the_phases_in_order(write, capsys):
    text = GOOD.replace("WEIGHTS", "0.5").replace("  p:\n", "  p:\n    every: 2\n    offset: 1\n")
    assert main(["schedule", str(write(text))]) == 0
    out = capsys.readouterr().out
    assert "one cycle of 2 tick(s)" in out
    tick0, tick1 = out.split("tick 1 (mod 2):")
    assert "IntegrateGroup" not in tick0 and "IntegrateGroup" in tick1
    assert tick1.index("IntegrateGroup") < tick1.index("Propagate") < tick1.index("Record")


@pytest.mark.parametrize("kind", ["npy", "h5", "h5-named", "flat"])
def test_explicit_weights_from_files(write, tmp_path, kind):
    w = np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    if kind == "npy":
        np.save(tmp_path / "w.npy", w)
        ref = "w.npy"
    elif kind == "flat":
        ref = "[0.1, 0.2, 0.3, 0.4, 0.5, 0.6]"  # one per synapse, in expansion order
    else:
        with h5py.File(tmp_path / "w.h5", "w") as f:
            f["W"] = w
            if kind == "h5-named":
                f["other"] = np.zeros(3)
        ref = "w.h5" if kind == "h5" else "{file: w.h5, dataset: W}"
    spec = neurosim.load(write(GOOD.replace("WEIGHTS", ref)))
    c = build(spec).connections["ab"]
    got = np.zeros((2, 3))
    np.add.at(got, (c.post, c.pre), c.weight0)
    if kind == "flat":
        np.testing.assert_allclose(np.sort(c.weight0), np.sort(w.ravel()))
    else:
        np.testing.assert_allclose(got, w)


def test_weights_file_errors_name_the_key(write, tmp_path, capsys):
    with h5py.File(tmp_path / "two.h5", "w") as f:
        f["a"] = np.zeros((2, 3))
        f["b"] = np.zeros((2, 3))
    for ref, msg in (("missing.npy", "weights file not found"),
                     ("two.h5", "holds 2 datasets"),
                     ("{file: two.h5, dataset: c}", "no dataset 'c'")):
        p = write(GOOD.replace("WEIGHTS", ref))
        assert main(["validate", str(p)]) == 2
        err = capsys.readouterr().err
        assert msg in err and "connections.0.weights" in err and err.startswith(f"{p}:")


def test_checkpoint_and_restore_from_the_cli(write, tmp_path):
    text = GOOD.replace("WEIGHTS", "0.5")
    p = write(text)
    full, first, rest = tmp_path / "full.h5", tmp_path / "first.h5", tmp_path / "rest.h5"
    ck = tmp_path / "state.pkl"
    assert main(["run", str(p), "-o", str(full), "--ticks", "40", "--quiet"]) == 0
    assert main(["run", str(p), "-o", str(first), "--ticks", "20", "--checkpoint", str(ck),
                 "--quiet"]) == 0
    assert main(["run", str(p), "-o", str(rest), "--ticks", "20", "--restore", str(ck),
                 "--quiet"]) == 0
    with h5py.File(full) as f, h5py.File(first) as a, h5py.File(rest) as b:
        joined = np.concatenate([a["groups/b/vm"][()], b["groups/b/vm"][()]])
        np.testing.assert_array_equal(joined, f["groups/b/vm"][()])
        assert list(b["ticks"][()]) == list(range(20, 40))


def test_the_synthant_plugin_is_an_entry_point():
    assert "synthant" in available()


def test_group_events_are_rising_edges(write, tmp_path):
    text = """
neurosim: 1
ticks: 30
processes:
  p:
    groups:
      a: {shape: 2}
      b: {shape: 3}
stimuli:
  - {group: a, mode: clamp, values: [0.0, 1.0], from_tick: 5, to_tick: 9}
  - {group: a, mode: clamp, values: [1.0, 0.0], from_tick: 20, to_tick: 21}
  - {group: b, mode: clamp, values: [0.0, 0.5, 0.0], from_tick: 20, to_tick: 20}
record:
  events:
    - {group: a, kind: pulse, payload: [b]}
"""
    out = tmp_path / "ev.h5"
    assert main(["run", str(write(text)), "-o", str(out), "--quiet"]) == 0
    from neurosim.trace import Trace

    with Trace(out) as tr:
        ev = tr.events("pulse")
    assert [e["tick"] for e in ev] == [5, 20]
    assert ev[0]["payload"]["a"] == {"cells": [1], "values": [1.0]}
    assert ev[1]["payload"]["b"] == {"cells": [1], "values": [0.5]}
