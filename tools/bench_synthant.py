"""Closed-loop throughput of the SyntheticAnt: ticks/s with recording on, and a breakdown.

Runs each system (by default the whole ant, ``systems/experiments/manipulation.yaml``, and
the lower layers, ``systems/synthant/body.yaml``) on one core, recording as in the file, on
the numpy backend, the compiled one, or both side by side (the repeats interleaved, so the
load of the machine hits both alike; the ratio compiled / numpy is printed). Then once more
per backend with every operation wrapped in a timer, to split the tick into sensors, module
other, groups, connections, physics, recording and the loop. The instrumented run is slower;
its shares are applied to the plain run's tick time. ``--clock cpu`` times the plain runs by
the process's CPU time, for a machine loaded by other work. Under the compiled backend a fused
segment, ``Compiled[...]``, runs inputs, groups, stimuli and the guard, or the connections,
in one call: it is accounted by its operation's phase.

Usage::

    python tools/bench_synthant.py [SYSTEM ...] [--backend numpy|compiled|both]
                                   [--ticks 20000] [--repeats 3] [--clock wall|cpu]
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
SYSTEMS = [ROOT / "systems" / "experiments" / "manipulation.yaml",
           ROOT / "systems" / "synthant" / "body.yaml"]
# phase of an operation -> its line of the breakdown (a phase not listed counts as the loop)
SHARE = {"inputs": "groups", "groups": "groups", "stimuli": "groups", "guard": "groups",
         "connections": "connections"}


def make(system: Path, out: Path, backend: str):
    # enough episodes that the run never ends early: every timed tick is a real tick
    spec = neurosim.load(system)
    overrides = ["episodes.count=1000000"] if spec.episodes else []
    built = build(neurosim.load(system, overrides), backend=backend)
    assert built.backend == backend, f"asked for {backend}, built {built.backend}"
    sim = Simulator(built)
    rec = make_recorder(built, out)
    rec.open()
    return sim, rec


def plain_rates(system: Path, backends: list[str], ticks: int, repeats: int, tmp: Path,
                clock=time.perf_counter) -> dict[str, float]:
    """Median ticks/s per backend, a fresh simulator per repeat, backends interleaved."""
    rates: dict[str, list[float]] = {b: [] for b in backends}
    for k in range(repeats):
        for b in backends:
            sim, rec = make(system, tmp / f"plain_{b}{k}.h5", b)
            sim.run(100, rec)  # warm up
            t0 = clock()
            start = sim.tick
            sim.run(ticks, rec)
            rates[b].append((sim.tick - start) / (clock() - t0))
            rec.close()
    return {b: statistics.median(v) for b, v in rates.items()}


def _timed(fn, acc: dict, key: str):
    clock = time.perf_counter

    def wrapper(*args, **kw):
        t0 = clock()
        try:
            return fn(*args, **kw)
        finally:
            acc[key] += clock() - t0

    return wrapper


def breakdown(system: Path, backend: str, ticks: int, tmp: Path) -> dict[str, float]:
    sim, rec = make(system, tmp / f"timed_{backend}.h5", backend)
    acc = dict.fromkeys(["physics", "sensors", "module other", "groups", "connections",
                         "recording"], 0.0)
    for op in {id(op): op for ops in sim.ops for op in ops}.values():  # each op once
        if op.phase in SHARE:
            op.step = _timed(op.step, acc, SHARE[op.phase])
    rec.record = _timed(rec.record, acc, "recording")
    world_classes = set()
    for bm in sim.built.modules.values():
        m = bm.module
        if hasattr(m, "world") and hasattr(m, "_sense"):
            m._sense = _timed(m._sense, acc, "sensors")
            world_classes.add(type(m.world))
        m.step = _timed(m.step, acc, "module other")
    # the arena rebuilds its world every episode: time the class's method (and restore it)
    drives = {cls: cls.drive for cls in world_classes}
    for cls, fn in drives.items():
        cls.drive = _timed(fn, acc, "physics")
    try:
        t0 = time.perf_counter()
        sim.run(ticks, rec)
        total = time.perf_counter() - t0
    finally:
        for cls, fn in drives.items():
            cls.drive = fn
    rec.close()
    # module step time includes physics and sensors: keep only the rest in "module other"
    acc["module other"] -= acc["physics"] + acc["sensors"]
    acc["loop overhead"] = total - sum(acc.values())
    return {k: v / total for k, v in acc.items()}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("systems", nargs="*", default=[str(s) for s in SYSTEMS])
    ap.add_argument("--backend", choices=["numpy", "compiled", "both"], default="both")
    ap.add_argument("--ticks", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--clock", choices=["wall", "cpu"], default="wall",
                    help="cpu: time the plain runs by the process's CPU time (the recorder's "
                         "writer thread included), which a loaded machine disturbs less")
    args = ap.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    backends = ["numpy", "compiled"] if args.backend == "both" else [args.backend]
    results = {}
    for system in map(Path, args.systems):
        with tempfile.TemporaryDirectory() as d:
            tmp = Path(d)
            clock = time.process_time if args.clock == "cpu" else time.perf_counter
            rates = plain_rates(system, backends, args.ticks, args.repeats, tmp, clock)
            shares = {b: breakdown(system, b, args.ticks, tmp) for b in backends}
        per = "CPU second" if args.clock == "cpu" else "second"
        print(f"{system.relative_to(ROOT) if system.is_relative_to(ROOT) else system}: ticks per "
              f"{per} with recording on, one core (median of {args.repeats} x {args.ticks} "
              "ticks)")
        for b in backends:
            tick_us = 1e6 / rates[b]
            print(f"  {b:8s} {rates[b]:8,.0f} ticks/s ({tick_us:.1f} us/tick):  " + ",  ".join(
                f"{k} {v * tick_us:.1f}" for k, v in sorted(shares[b].items(),
                                                            key=lambda kv: -kv[1])))
        if len(backends) == 2:
            print(f"  compiled / numpy {rates['compiled'] / rates['numpy']:.2f}")
        results[system] = rates, shares
    return results


if __name__ == "__main__":
    main()
