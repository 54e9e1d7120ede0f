"""The tick as one ordered list: what runs is what is printed; declared writes are checked;
the closing tick of an episode (docs/design.md §3)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import neurosim
import tests._modules  # noqa: F401  (registers test.echo)
from neurosim.build import build
from neurosim.cli import main
from neurosim.errors import BuildError
from neurosim.modules import Module, Port
from neurosim.ops import Operation, Ticks
from neurosim.runner import run
from neurosim.schedule import PHASES, check, flat
from neurosim.simulator import Simulator
from neurosim.trace import Trace
from neurosim.types.base import Params
from neurosim.types.registry import MODULES

pytestmark = pytest.mark.usefixtures("backend")  # every test on both backends


@MODULES.register("test.probe")
class Probe(Module):
    """Logs (tick, closing, its input) at every step; writes its input to its output."""

    def __init__(self, params: Params, ctx):
        super().__init__(params, ctx)
        self.inputs = {"x": Port(1)}
        self.outputs = {"y": Port(1)}
        self.log: list[tuple[int, bool, float]] = []

    def step(self, inputs, outputs):
        self.log.append((self.ctx.tick, self.ctx.closing, float(inputs["x"][0])))
        outputs["y"][:] = inputs["x"]


def sim_of(text: str, **kw) -> Simulator:
    return Simulator(build(neurosim.loads(text), **kw))


MIXED = """
neurosim: 1
episodes: {count: 4, timeout: 6}
processes:
  io:
    module: {type: test.echo, params: {size: 1, period: 4}, inputs: {x: a}, outputs: {y: b}}
    groups:
      a: {shape: 1, neuron: {type: random_spike, probability: 1.0}}
      b: {shape: 1, neuron: {type: linear_threshold, persistence: 1.0}, reset: episode}
  slow:
    every: 2
    offset: 1
    module: {type: test.probe, inputs: {x: b}, outputs: {y: c}}
    groups:
      c: {shape: 1}
connections:
  - {source: a, target: c, synapse: {type: hebbian, learning_rate: 0.1}}
  - {source: b, target: c, delay: {type: uniform, value: 2}}
stimuli:
  - {group: a, mode: multiply, values: 0.5, from_tick: 3}
record:
  groups: {b: [act]}
  events:
    - {kind: high, group: b, threshold: 2.0}
"""


def test_the_loop_runs_exactly_the_printed_list():
    sim = sim_of(MIXED)
    ran: list[str] = []
    ops_once = {id(op): op for ops in sim.ops for op in ops}  # one op may be at every position
    for op in ops_once.values():
        op.step = (lambda f, name: lambda t: (ran.append(name), f(t)))(op.step, op.name)
    for _ in range(sim.cycle * 3):
        ran.clear()
        k = sim.tick % sim.cycle
        sim.run(1)
        assert ran == [op.name for op in dict(sim.schedule())[k]]
    # the phases in their fixed order, EndTick last
    for _k, ops in sim.schedule():
        order = [PHASES.index(op.phase) for op in ops]
        assert order == sorted(order) and ops[-1].phase == "end"
    names = [op.name for op in flat(dict(sim.schedule())[1])]
    assert "StepModule(slow: test.probe)" in names
    assert "StepModule(slow: test.probe)" not in [op.name for op in flat(dict(sim.schedule())[0])]
    assert {"CheckFinite(all group states)", "DetectEdge(high: b >= 2)", "Record"} <= set(names)


def test_schedule_command_prints_the_list(tmp_path, capsys):
    path = tmp_path / "mixed.yaml"
    path.write_text(MIXED)
    assert main(["schedule", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    sim = sim_of(MIXED)
    printed = []
    for line in lines[1:]:
        if line.startswith("tick "):
            continue
        numbered = line[:6].strip().endswith(".")
        text = line.split(None, 2)[2] if numbered else line.split(None, 1)[1]  # a fused member
        if text != "one call of:":  # the compiled segment's heading
            printed.append(text)
    assert printed == [op.name for _, ops in sim.schedule() for op in flat(ops)]
    assert lines[0].startswith("# ") and "one cycle of 2 tick(s)" in lines[0]


CLAMPS = """neurosim: 1
processes:
  p:
    groups:
      a: {shape: 2}
stimuli:
  - {group: a, mode: clamp, values: 1.0, from_tick: FIRST0, to_tick: 20, every: EVERY}
  - {group: a, mode: clamp, values: 2.0, from_tick: FIRST1, every: EVERY}
"""


def clamps(first0=0, first1=10, every=1) -> str:
    return (CLAMPS.replace("FIRST0", str(first0)).replace("FIRST1", str(first1))
            .replace("EVERY", str(every)))


def test_two_clamps_of_one_group_at_one_tick_are_a_build_error(tmp_path, capsys):
    with pytest.raises(BuildError) as err:
        sim_of(clamps())
    msg = str(err.value)
    assert "ApplyStimulus(a, clamp) (stimuli.0, <string>:7:5) and ApplyStimulus(a, clamp)" in msg
    assert "'a.act'" in msg and "stimuli phase of tick 10" in msg
    assert msg.startswith("<string>:8:5: error: stimuli.1: ")
    path = tmp_path / "clamps.yaml"
    path.write_text(clamps())
    for cmd in ("validate", "run"):
        assert main([cmd, str(path), "--quiet"] if cmd == "run" else [cmd, str(path)]) == 2
        err_lines = capsys.readouterr().err.strip().splitlines()
        assert len(err_lines) == 1 and f"{path}:8:5: error: stimuli.1:" in err_lines[0]


def test_clamps_that_never_meet_build():
    sim_of(clamps(first1=21))  # after the first one's last tick
    sim_of(clamps(first0=0, first1=1, every=2))  # interleaved: even and odd ticks
    sim_of(CLAMPS.replace("mode: clamp, values: 2.0", "mode: add, values: 2.0")
           .replace("FIRST0", "0").replace("FIRST1", "0").replace("EVERY", "1"))  # an update


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 30), st.one_of(st.none(), st.integers(0, 60)), st.integers(1, 7),
       st.integers(0, 30), st.one_of(st.none(), st.integers(0, 60)), st.integers(1, 7))
def test_ticks_meet_at_the_first_common_tick(f0, l0, e0, f1, l1, e1):
    a, b = Ticks(f0, l0, e0), Ticks(f1, l1, e1)

    def ticks(x: Ticks) -> set[int]:
        return {t for t in range(x.first, 400, x.every) if x.last is None or t <= x.last}

    common = ticks(a) & ticks(b)
    assert a.meets(b) == (min(common) if common else None)


def test_an_operation_reading_a_missing_state_is_a_build_error():
    built = build(neurosim.loads(clamps(first1=21)))
    bad = Operation("Spy", "guard", lambda t: None, reads=frozenset({"a.nothing"}))
    with pytest.raises(BuildError, match=r"operation Spy reads 'a.nothing', which this system"):
        check([built.schedule.ops[0] + [bad]], built)


# --- the closing tick -----------------------------------------------------------------------

def test_a_module_end_makes_the_next_tick_the_closing_tick():
    sim = sim_of(MIXED)
    ctx = sim.built.modules["io"].ctx
    sim.run(4)  # ticks 0-3; the echo asks at tick 3 ((t + 1) % 4 == 0)
    assert ctx.closing and sim.episodes == []
    sim.run(1)  # tick 4 is the closing tick: the episode ends after it
    assert not ctx.closing and sim.episodes == [(0, 0, 4, "goal")]
    assert sim.episode_start == 5
    # the probe (due at odd ticks) saw closing exactly at the closing ticks it ran in
    sim.run(100)
    eps = sim.episodes
    closing_ticks = {e[2] for e in eps if e[3] == "goal"}
    log = sim.built.modules["slow"].module.log
    assert [t for t, closing, _ in log if closing] == [t for t, _, _ in log if t in closing_ticks]
    assert all(e[2] - e[1] + 1 <= 6 or e[3] == "goal" for e in eps)


def test_the_closing_tick_carries_the_last_outputs_to_every_module():
    text = """
neurosim: 1
episodes: {count: 1}
processes:
  io:
    module: {type: test.echo, params: {size: 1, period: 3}, inputs: {x: a}, outputs: {y: b}}
    groups:
      a: {shape: 1, neuron: {type: random_spike, probability: 1.0}}
      b: {shape: 1}
  next:
    module: {type: test.probe, inputs: {x: b}, outputs: {y: c}}
    groups:
      c: {shape: 1}
"""
    sim = sim_of(text)
    assert sim.run(50) == "episodes"
    assert sim.episodes == [(0, 0, 3, "goal")]
    # the echo's output of tick 2 (its request) reaches b and the probe at tick 3
    assert sim.built.modules["next"].module.log[-1] == (3, True, 1.0)


def test_a_request_on_the_timeout_tick_closes_one_tick_later():
    # timeout 4: the limit tick is 3, where the echo (period 4) asks: the goal wins
    sim = sim_of(MIXED.replace("timeout: 6", "timeout: 4"))
    sim.run(5)
    assert sim.episodes == [(0, 0, 4, "goal")]
    sim = sim_of(MIXED.replace("period: 4", "period: null"))  # timeouts end at the limit
    sim.run(12)
    assert sim.episodes == [(0, 0, 5, "timeout"), (1, 6, 11, "timeout")]


def test_a_checkpoint_with_a_closing_tick_pending_restores_it(tmp_path):
    ref = sim_of(MIXED)
    ref.run(4)
    assert ref.built.modules["io"].ctx.closing
    ref.save(tmp_path / "closing.pkl")
    ref.run(30)
    again = sim_of(MIXED)
    again.restore(tmp_path / "closing.pkl")
    assert again.built.modules["io"].ctx.closing
    again.run(30)
    assert again.episodes == ref.episodes
    np.testing.assert_array_equal(again.built.pool, ref.built.pool)


def test_the_trace_lists_the_closing_tick(tmp_path):
    spec = neurosim.loads(MIXED)
    out = tmp_path / "t.h5"
    run(spec, out, ticks=30)
    with Trace(out) as tr:
        ends = [e["end_tick"] for e in tr.episodes]
        starts = [e["start_tick"] for e in tr.episodes]
        assert ends[:2] == [4, 8] and starts[1:3] == [5, 9]
        assert set(ends) <= set(tr.ticks.tolist())  # the closing tick's row is recorded
        assert [e["episode"] for e in tr.events("start")] == list(range(len(starts)))
