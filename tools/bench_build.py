"""Build time and first-run compile time of the engine network (tools/bench_engine.py).

Each figure comes from a fresh Python process, as a user's run would see it: the import of
neurosim, ``build()``, the first ``Simulator.run(1)`` (where numba compiles, or loads from its
cache, the kernels it needs) and a second ``run(1)`` for comparison; then the peak memory of
a second build (tracemalloc, kept out of the timed one). For the compiled backend the process
runs twice with ``NUMBA_CACHE_DIR`` set to one new empty directory: cold (nothing cached: the
first-run compile time) and warm (everything cached: the build time a user sees from then
on). The numpy backend is the reference.

Usage::

    python tools/bench_build.py [--size 10000]      # N = 10 000: 1M synapses
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

HERE = Path(__file__).resolve().parent


def child(n: int, backend: str) -> dict[str, float]:
    """Time import, build and the first ticks in this process (the child's side)."""
    t0 = time.perf_counter()
    import neurosim
    from neurosim.build import build
    from neurosim.simulator import Simulator

    sys.path.insert(0, str(HERE))
    from bench_engine import system_text

    t1 = time.perf_counter()
    spec = neurosim.loads(system_text(n))
    t2 = time.perf_counter()
    built = build(spec, backend=backend)
    t3 = time.perf_counter()
    sim = Simulator(built)
    sim.run(1)
    t4 = time.perf_counter()
    sim.run(1)
    t5 = time.perf_counter()
    tracemalloc.start()
    build(neurosim.loads(system_text(n)), backend=backend)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {"import_s": t1 - t0, "load_s": t2 - t1, "build_s": t3 - t2,
            "first_run_s": t4 - t3, "second_run_s": t5 - t4, "peak_MiB": peak / 2**20,
            "synapses": sum(c.n for c in built.connections.values()),
            "backend": built.backend}


def spawn(n: int, backend: str, cache: str | None) -> dict[str, float]:
    env = dict(os.environ)
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = cache
    out = subprocess.run([sys.executable, __file__, "--child", backend, "--size", str(n)],
                         env=env, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=10000)
    ap.add_argument("--child", choices=["numpy", "compiled"], help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(child(args.size, args.child)))
        return None
    with tempfile.TemporaryDirectory() as cache:
        runs = {"numpy": spawn(args.size, "numpy", None),
                "compiled, cold cache": spawn(args.size, "compiled", cache),
                "compiled, warm cache": spawn(args.size, "compiled", cache)}
    r = runs["numpy"]
    print(f"N={args.size:,} ({r['synapses']:,} synapses), seconds in a fresh process:")
    for name, r in runs.items():
        print(f"  {name:21s} import {r['import_s']:.2f}  load {r['load_s']:.2f}  "
              f"build {r['build_s']:.3f}  first run(1) {r['first_run_s']:.3f}  "
              f"second run(1) {r['second_run_s']:.4f}  peak build memory "
              f"{r['peak_MiB']:.0f} MiB  [{r['backend']}]")
    return runs


if __name__ == "__main__":
    main()
