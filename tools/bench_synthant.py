"""Closed-loop throughput of the SyntheticAnt: ticks/s with recording on, and a breakdown.

Runs ``systems/synthant.yaml`` (or another system) on one core for a number of ticks twice:
once as is (the figure to report: whole closed loop, recording to HDF5 on), once with every
operation wrapped in a timer to split the tick into physics, sensors, neural update (groups
and connections) and recording. The instrumented run is slower; its shares are applied to the
plain run's tick time.

Usage::

    python tools/bench_synthant.py [SYSTEM] [--ticks 20000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import neurosim
from neurosim.build import build
from neurosim.runner import make_recorder
from neurosim.simulator import Simulator

ROOT = Path(__file__).resolve().parents[1]


def make(system: Path, out: Path):
    # enough episodes that the run never ends early: every timed tick is a real tick
    spec = neurosim.load(system)
    overrides = ["episodes.count=1000000"] if spec.episodes else []
    built = build(neurosim.load(system, overrides))
    sim = Simulator(built)
    rec = make_recorder(built, out)
    rec.open()
    return sim, rec


def plain_rate(system: Path, ticks: int, repeats: int, tmp: Path) -> float:
    rates = []
    for k in range(repeats):
        sim, rec = make(system, tmp / f"plain{k}.h5")
        sim.run(100, rec)  # warm up
        t0 = time.perf_counter()
        start = sim.tick
        sim.run(ticks, rec)
        rates.append((sim.tick - start) / (time.perf_counter() - t0))
        rec.close()
    return statistics.median(rates)


def _timed(fn, acc: dict, key: str):
    clock = time.perf_counter

    def wrapper(*args, **kw):
        t0 = clock()
        try:
            return fn(*args, **kw)
        finally:
            acc[key] += clock() - t0

    return wrapper


def breakdown(system: Path, ticks: int, tmp: Path) -> dict[str, float]:
    sim, rec = make(system, tmp / "timed.h5")
    acc = dict.fromkeys(["physics", "sensors", "module other", "groups", "connections",
                         "recording"], 0.0)
    share = {"inputs": "groups", "groups": "groups", "stimuli": "groups",
             "connections": "connections"}
    for op in {id(op): op for ops in sim.ops for op in ops}.values():  # each op once
        if op.phase in share:
            op.step = _timed(op.step, acc, share[op.phase])
    rec.record = _timed(rec.record, acc, "recording")
    for bm in sim.built.modules.values():
        m = bm.module
        if hasattr(m, "world") and hasattr(m, "_sense"):
            m._sense = _timed(m._sense, acc, "sensors")
            # the arena rebuilds its world every episode: time the class's method
            world_cls = type(m.world)
            world_cls.drive = _timed(world_cls.drive, acc, "physics")
        m.step = _timed(m.step, acc, "module other")
    t0 = time.perf_counter()
    sim.run(ticks, rec)
    total = time.perf_counter() - t0
    rec.close()
    # module step time includes physics and sensors: keep only the rest in "module other"
    acc["module other"] -= acc["physics"] + acc["sensors"]
    acc["loop overhead"] = total - sum(acc.values())
    return {k: v / total for k, v in acc.items()}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("system", nargs="?", default=str(ROOT / "systems" / "synthant.yaml"))
    ap.add_argument("--ticks", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    system = Path(args.system)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        rate = plain_rate(system, args.ticks, args.repeats, tmp)
        shares = breakdown(system, args.ticks, tmp)
    tick_us = 1e6 / rate
    print(f"{system.name}: {rate:,.0f} ticks/s with recording on, one core "
          f"({tick_us:.1f} us/tick; median of {args.repeats} x {args.ticks} ticks)")
    for k, v in sorted(shares.items(), key=lambda kv: -kv[1]):
        print(f"  {k:14s} {100 * v:5.1f} %  ~{v * tick_us:6.1f} us/tick")
    return rate, shares


if __name__ == "__main__":
    main()
