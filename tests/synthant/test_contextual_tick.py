"""The contextual module's quiet tick (no encounter, no search) makes no arrays: it reads its
ports as numbers and writes its codes into preallocated buffers."""

from pathlib import Path

import neurosim
from neurosim.build import build
from neurosim.simulator import Simulator
from tests._alloc import peak_allocated

ROOT = Path(__file__).resolve().parents[2]
# the golden recipe's system (tools/update_golden.py): run 1 stores a sequence within 1000 ticks
SETS = ["seed=4", "episodes.count=3", "episodes.first_timeout=9000", "episodes.timeout=4000",
        "processes.arena.module.params.arena.feeder_distance=1.2",
        "processes.arena.module.params.manipulations.0.from_run=2"]


def test_a_quiet_tick_with_a_memory_allocates_next_to_nothing():
    built = build(neurosim.load(ROOT / "systems/experiments/landmark_stability.yaml", SETS))
    sim = Simulator(built)
    bm = built.modules["contextual"]
    mod, inputs, outputs = bm.module, bm.inputs, bm.outputs
    sim.run(50)  # init builds the memory
    while not mod.memory.ltm and sim.tick < 3000:
        sim.run(50)
    sim.run(30)
    assert mod.memory.ltm and mod.memory.expectations()  # vector target and missing check live
    assert not mod.search.active
    mod.step(inputs, outputs)  # the kernels compiled or loaded
    # Python numbers and lists only (a few hundred bytes): the numpy step this replaced held
    # ~2.7 kB at its peak, two dozen small arrays per tick
    assert peak_allocated(lambda: [mod.step(inputs, outputs) for _ in range(20)]) < 1_200
