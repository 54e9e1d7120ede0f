"""The example systems run and do what their comments say."""

import numpy as np
import pytest

import neurosim
from neurosim.build import build
from neurosim.cli import main
from neurosim.simulator import Simulator
from neurosim.trace import Trace

pytestmark = pytest.mark.usefixtures("backend")  # every test on both backends


def run_example(root, name, ticks=None):
    sim = Simulator(build(neurosim.load(root / "systems" / "examples" / f"{name}.yaml")))
    sim.run(ticks)
    return sim


def test_wta_ring_keeps_one_bump_at_the_stronger_input(root):
    sim = run_example(root, "wta_ring")
    act = sim.built.groups["ring"].states["act"]
    assert act.argmax() == 7
    assert act[7] > 0.9
    assert np.all(act[10:] < 0.05)  # the weaker bump at 17 lost
    assert (act > 0.5).sum() == 3   # the bump is the winner and its two neighbours


def test_hebbian_association_recalls_the_target(root):
    spec = neurosim.load(root / "systems" / "examples" / "hebbian_association.yaml")
    sim = Simulator(build(spec))
    sim.run(120)
    target = sim.built.groups["target"].states["act"]
    assert np.all(target == 0)  # cue and teacher off
    sim.run(60)
    np.testing.assert_allclose(target, [0, 0, 0, 1, 0, 1])  # recall from the cue alone
    w = sim.built.connections["association"]
    c = w.states["weight"]
    learned = {(int(i), int(j)) for i, j, x in zip(w.post, w.pre, c, strict=True) if x > 0}
    assert learned == {(i, j) for i in (3, 5) for j in (0, 2)}
    assert c.max() == pytest.approx(0.5)  # saturated at w_max


def test_delay_line_profile(root):
    sim = Simulator(build(neurosim.load(root / "systems" / "examples" / "delay_line.yaml")))
    out = []
    for _ in range(15):
        sim.run(1)
        out.append(float(sim.built.groups["readout"].states["act"][0]))
    # pulse on source at tick 2 -> line at tick 4 (one hop + delay 1) -> readout at 4+1+d,
    # d = round(6 * dist / 3.5) for the line cells' distances 0.5, 1.5, 2.5, 3.5 to x = 4.5
    expected = np.zeros(15)
    for d in (1, 3, 4, 6):
        expected[5 + d] += 2 * 0.125
    np.testing.assert_allclose(out, expected)


@pytest.mark.parametrize("name", ["wta_ring", "hebbian_association", "delay_line"])
def test_examples_run_from_the_cli_and_write_traces(root, name, tmp_path, capsys):
    out = tmp_path / f"{name}.h5"
    assert main(["run", str(root / "systems" / "examples" / f"{name}.yaml"), "-o", str(out),
                 "--quiet"]) == 0
    with Trace(out) as tr:
        spec = neurosim.load(root / "systems" / "examples" / f"{name}.yaml")
        assert len(tr.ticks) == spec.run_ticks
        for g, states in spec.record.groups.items():
            for s in states:
                assert tr.group(g, s).shape[0] == spec.run_ticks
    assert main(["inspect", str(out)]) == 0
    assert name in capsys.readouterr().out
