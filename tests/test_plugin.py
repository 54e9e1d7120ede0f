"""The plugin API: one import module, named random streams, peers, and the plugin staying on it."""

import ast
from pathlib import Path

import numpy as np
import pytest

import neurosim
from neurosim import plugin
from neurosim.build import build
from neurosim.plugin import MODULES, Field, Module, ModuleContext, Params, Port
from neurosim.seeding import stream
from neurosim.simulator import Simulator

pytestmark = pytest.mark.usefixtures("backend")  # every test on both backends


@MODULES.register("test.streams")
class Streams(Module):
    """Draws one number per episode from ``ctx.stream("episode", k)``; reads its peers in init.

    It ends each episode after five steps, with ``"miss"`` in every third episode.
    """

    class Params(Params):
        size: int = Field(1, ge=1)

    def __init__(self, params: Params, ctx: ModuleContext) -> None:
        super().__init__(params, ctx)
        self.outputs = {"y": Port(params.size)}
        self.draws: list[float] = []
        self.peer_names: list[str] = []
        self.noise = np.zeros(1)
        self.steps = 0

    def init(self, outputs: dict[str, np.ndarray]) -> None:
        self.peer_names = sorted(self.ctx.peers)
        assert self.ctx.peers[self.ctx.name] is self

    def on_episode_start(self, index: int) -> None:
        self.draws.append(float(self.ctx.stream("episode", index).random()))
        self.steps = 0

    def step(self, inputs: dict[str, np.ndarray], outputs: dict[str, np.ndarray]) -> None:
        self.noise[:] = self.ctx.rng.random()
        self.steps += 1
        if self.steps == 5:
            self.ctx.end_episode("goal" if self.ctx.episode % 3 else "miss")

    def recordables(self) -> dict[str, np.ndarray]:
        return {"noise": self.noise}


SYSTEM = """
neurosim: 1
name: streams
ticks: 60
seed: 3
episodes: {count: 8, timeout: 100}
processes:
  first:
    module: {type: test.streams, outputs: {y: a}}
    groups:
      a: {shape: 1}
  second:
    module: {type: test.streams, outputs: {y: b}}
    groups:
      b: {shape: 1}
"""


def ctx(seed: int = 3, name: str = "arena") -> ModuleContext:
    return ModuleContext(name=name, dt=0.1, rng=np.random.default_rng(0), seed=seed)


# --------------------------------------------------------------------------- ctx.stream


def test_same_arguments_give_the_same_stream_whatever_was_drawn():
    c = ctx()
    first = c.stream("episode", 4).random(5)
    c.stream("episode", 3).random(1000)  # another stream's draws change nothing
    c.rng.random(100)
    np.testing.assert_array_equal(c.stream("episode", 4).random(5), first)
    np.testing.assert_array_equal(ctx().stream("episode", 4).random(5), first)


@pytest.mark.parametrize("other", [
    lambda: ctx().stream("episode", 5),        # another key
    lambda: ctx().stream("noise", 4),          # another name
    lambda: ctx().stream("episode", "4"),      # a str key is not the int key
    lambda: ctx().stream("episode", 4, 0),     # one more key
    lambda: ctx().stream("episode4"),          # keys are not concatenated into the name
    lambda: ctx(seed=4).stream("episode", 4),  # another system seed
    lambda: ctx(name="other").stream("episode", 4),  # another process
])
def test_different_arguments_give_independent_streams(other):
    base = ctx().stream("episode", 4).random(8)
    assert not np.allclose(other().random(8), base)


def test_a_named_stream_is_not_the_module_rng():
    c = ModuleContext(name="m", dt=0.1, rng=stream(3, "module", "m"), seed=3)
    assert c.stream("rng").random() != c.rng.random()


@pytest.mark.parametrize("key, error", [(1.5, TypeError), (True, TypeError), (-1, ValueError),
                                        (2**32, ValueError)])
def test_bad_stream_keys_are_refused(key, error):
    with pytest.raises(error):
        ctx().stream("episode", key)


# --------------------------------------------------------------------------- in a system


def _run(seed: int | None = None, ticks: int = 60) -> Simulator:
    sim = Simulator(build(neurosim.loads(SYSTEM), seed=seed))
    sim.run(ticks)
    return sim


def test_the_build_gives_the_seed_and_the_peers():
    sim = _run()
    first, second = (sim.built.modules[n].module for n in ("first", "second"))
    assert first.peer_names == second.peer_names == ["first", "second"]
    assert first.ctx.peers["second"] is second
    with pytest.raises(TypeError):
        first.ctx.peers["x"] = first  # read-only
    assert len(first.draws) == 8
    expected = [float(stream(3, "module", "first", "episode", k).random())
                for k in range(8)]
    assert first.draws == expected
    assert first.draws != second.draws  # each process has its own streams
    assert _run(seed=4).built.modules["first"].module.draws != expected


def test_a_restored_run_keeps_the_streams(tmp_path):
    whole = _run()
    half = Simulator(build(neurosim.loads(SYSTEM)))
    half.run(20)
    half.save(tmp_path / "ck.pkl")
    # restored into a build of another seed: the checkpoint's streams go on
    rest = Simulator(build(neurosim.loads(SYSTEM), seed=99))
    rest.restore(tmp_path / "ck.pkl")
    rest.run(40)
    a, b = (s.built.modules["first"].module for s in (whole, rest))
    assert b.draws == a.draws
    np.testing.assert_array_equal(b.noise, a.noise)


def test_run_summary_counts_episodes_by_outcome(write, capsys):
    from neurosim.cli import main

    assert main(["run", str(write(SYSTEM)), "--no-trace"]) == 0
    # episodes 0, 3, 6 end with "miss", the others with "goal"
    summary, durations = capsys.readouterr().out.strip().splitlines()
    assert summary.startswith("streams: ")
    assert summary.endswith(" ticks, 8 episodes: 5 goal, 3 miss")
    assert durations.startswith("duration per episode (s): ")
    assert len(durations.split(": ")[1].split()) == 8


def test_episode_durations_count_both_end_ticks():
    from neurosim.cli import episode_durations

    # ticks 0..29 and 30..89 at dt 0.1: 3 s and 6 s
    assert episode_durations([(0, 0, 29, "goal"), (1, 30, 89, "timeout")], 0.1) == (
        "duration per episode (s): 3.0 6.0")


# --------------------------------------------------------------------------- the plugin


def test_every_exported_name_exists():
    missing = [name for name in plugin.__all__ if not hasattr(plugin, name)]
    assert missing == []


def _neurosim_imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        found |= {n for n in names if n.split(".")[0] == "neurosim"}
    return found


def test_the_synthant_plugin_imports_the_engine_only_through_the_plugin_api():
    import synthant

    root = Path(synthant.__file__).parent
    # the paper's experiments also run systems and read traces: the engine's user API
    user_api = {"neurosim", "neurosim.runner", "neurosim.simulator", "neurosim.spec",
                "neurosim.trace"}
    wrong = {}
    for path in sorted(root.rglob("*.py")):
        allowed = {"neurosim.plugin"} | (user_api if "paper" in path.parts else set())
        extra = _neurosim_imports(path) - allowed
        if extra:
            wrong[str(path.relative_to(root))] = sorted(extra)
    assert wrong == {}
