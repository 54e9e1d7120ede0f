"""Engine benchmark: the reference network of docs/design.md §8, every runner side by side.

N leaky rate neurons (IQR linear threshold with persistence, v <- 0.9 v + W a + I,
a = max(v, 0)) under a constant drive group of N cells, a sparse random recurrent W of fan-in
k = min(100, N/10). The issue's rows are N = 100 (200 cells, 1.1k synapses), N = 1000 (100k
synapses) and N = 10 000 (1M synapses). Per size, in one process and interleaved (round r
times every runner once; the median per runner is given, so the load of the machine hits all
alike):

* neurosim, numpy backend and compiled backend (``build(..., backend=...)``), and the
  compiled backend with threaded connections when ``--threads N`` > 1 and the engine has
  the knob (skipped, and said so, when it does not);
* the floor, a hand-written numpy + scipy loop, and a hand-written numba loop of the whole
  run (``--threads``: with prange), both over neurosim's own matrix in neurosim's order of
  operations (tools/peers/reference.py): each runner's output after a few steps from zero
  must equal the floor's bit for bit ("="), which checks the engine;
* the peers Nengo 4.1 and ANNarchy 5.0 (1 thread, and ``--threads`` threads), from the
  ``bench`` extra (``.venv/bin/pip install -e '.[bench]'``); their sums run in their own order,
  so they are checked to 1e-9 ("~"). ANNarchy compiles each network (10-30 s).
  Brian2 could not be installed: on Python 3.11 pip picks Brian2 2.9.0 (2.10 needs Python
  >= 3.12), which fails to import with numpy >= 2.4 (``ndarray.ptp`` is gone), and the
  project's numpy is 2.4; a second numpy in the venv would change the other runs.

Printed: steps/s, the result check and the set-up time (build, or compile for numba and
ANNarchy); compiled / numba loop, compiled / ANNarchy, compiled / floor; build time of
both backends; the cost of recording ``pop.act`` every tick (compiled); and, where the
streamed bytes of a step exceed the caches' share (N = 10 000), the memory-bandwidth bound:
bytes per step (CSR data, indices and indptr, the state, and the x gathers) over the
bandwidth of a numpy copy of 200 MB (DRAM), and the same over a copy of the step's own size
(the 12 MB of N = 10 000 fit this machine's 32 MB L3).

Usage::

    python tools/bench_engine.py [--sizes 100 1000 10000] [--repeats 3] [--threads 2]
                                 [--peers nengo annarchy] [--steps S] [--clock wall|cpu]
"""

from __future__ import annotations

import argparse
import gc
import re
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import neurosim
from neurosim.build import build
from neurosim.runner import make_recorder
from neurosim.simulator import Simulator

sys.path.insert(0, str(Path(__file__).resolve().parent))
from peers.reference import (  # noqa: E402
    DECAY,
    DRIVE,
    Loop,
    Net,
    bytes_per_step,
    copy_bandwidth,
    floor,
    numba_loop,
)
from peers.simulators import PEERS  # noqa: E402

SYSTEM = """
neurosim: 1
name: bench_{n}
seed: 1
processes:
  net:
    groups:
      drive: {{shape: {n}, neuron: {{type: random_spike, probability: 1.0,
                                     spike_amplitude: {drive}}}}}
      pop: {{shape: {n}, neuron: {{type: linear_threshold, persistence: {decay}}}}}
connections:
  - {{name: input, source: drive, target: pop, pattern: one_to_one}}
  - name: recurrent
    source: pop
    target: pop
    pattern: one_to_one
    arborization: {{type: random, count: {k}}}
    synapse: {{type: fixed, weight: {w}}}
record:
  every: 1
  groups: {record}
"""

CHECK_STEPS = 30  # steps from zero before the results are compared (v still moves: 0.9^30)
MIN_SECONDS = 0.2  # of one timed repeat


def system_text(n: int, record: bool = False) -> str:
    k = max(1, min(100, n // 10))
    return SYSTEM.format(n=n, k=k, w=0.05 / k, decay=DECAY, drive=DRIVE,
                         record="{pop: [act]}" if record else "{}")


def build_backend(n: int, backend: str, threads: int = 1, record: bool = False):
    """Return (built, seconds) for ``backend``, or None when this engine cannot build it."""
    spec = neurosim.loads(system_text(n, record))
    kw = {"backend": backend} | ({"threads": threads} if threads > 1 else {})
    t0 = time.perf_counter()
    try:
        built = build(spec, **kw)
    except TypeError:  # an engine without the backend argument (or the threads knob)
        return None
    seconds = time.perf_counter() - t0
    if getattr(built, "backend", "numpy") != backend:
        return None
    return built, seconds


def neurosim_loop(built, recorder=None) -> Loop:
    sim = Simulator(built)
    pop = built.groups["pop"].states["act"]
    return Loop(lambda steps: sim.run(steps, recorder), lambda: pop.copy())


def calibrate(run: Callable[[int], None], steps: int) -> int:
    """Run once (the warm-up) and return the steps of a repeat of at least MIN_SECONDS."""
    t0 = time.perf_counter()
    run(steps)
    dt = time.perf_counter() - t0
    return steps if dt >= MIN_SECONDS else int(steps * MIN_SECONDS / max(dt, 1e-6)) + 1


def clock_of(name: str, cpu: bool) -> Callable[[], float]:
    """The process's CPU time with ``--clock cpu``, except for a threaded run (wall time)."""
    return time.perf_counter if not cpu or re.search(r" \d+t$", name) else time.process_time


def interleaved(runs: dict[str, Callable[[int], None]], steps: int, repeats: int,
                cpu: bool = False) -> dict[str, float]:
    """Median steps/s of each run, timed round-robin: repeat r times every run once."""
    counts = {k: calibrate(f, steps) for k, f in runs.items()}
    rates: dict[str, list[float]] = {k: [] for k in runs}
    for _ in range(repeats):
        for k, f in runs.items():
            clock = clock_of(k, cpu)
            gc.collect()
            t0 = clock()
            f(counts[k])
            rates[k].append(counts[k] / (clock() - t0))
    return {k: statistics.median(v) for k, v in rates.items()}


def check(loop: Loop, expected: dict[int, np.ndarray], lag: int, exact: bool) -> str:
    """Run ``loop`` CHECK_STEPS steps from zero; '=' bit-identical, '~' within 1e-9, else '!='."""
    loop.run(CHECK_STEPS)
    got, want = loop.act(), expected[CHECK_STEPS + lag]
    if np.array_equal(got, want):
        return "="
    diff = float(np.max(np.abs(got - want)))
    if not exact and np.allclose(got, want, rtol=1e-9, atol=1e-12):
        return f"~({diff:.0e})"
    return f"!=({diff:.1e})"


def bench_size(n: int, args, dram: float) -> dict:
    row: dict = {"N": n, "rate": {}, "same": {}, "setup_s": {}, "build_s": {}, "skipped": []}
    numpy_b = build_backend(n, "numpy")
    assert numpy_b is not None
    net = Net.of(numpy_b[0])
    row["synapses"] = int(net.matrix.nnz)
    ref = floor(net)
    expected = {}
    for k in range(1, CHECK_STEPS + 2):
        ref.run(1)
        expected[k] = ref.act()
    loops: dict[str, Loop] = {}
    candidates: list[tuple[str, Callable[[], tuple[Loop, int] | None], bool]] = []

    def backend(name: str, threads: int = 1):
        def make():
            b = numpy_b if name == "numpy" else build_backend(n, name, threads)
            if b is None:
                return None
            row["build_s"][name if threads == 1 else f"{name} {threads}t"] = b[1]
            return neurosim_loop(b[0]), 0
        return make

    candidates += [("numpy", backend("numpy"), True), ("compiled", backend("compiled"), True)]
    if args.threads > 1:
        candidates.append((f"compiled {args.threads}t", backend("compiled", args.threads), True))
    candidates += [("floor", lambda: (floor(net), 0), True),
                   ("numba", lambda: (numba_loop(net), 0), True)]
    if args.threads > 1:
        candidates.append((f"numba {args.threads}t", lambda: (numba_loop(net, args.threads), 0),
                           True))
    for peer in args.peers:
        candidates.append((peer, lambda p=peer: PEERS[p](net, 1), False))
        if args.threads > 1 and peer == "annarchy":
            candidates.append((f"annarchy {args.threads}t",
                               lambda: PEERS["annarchy"](net, args.threads), False))
    for name, make, exact in candidates:
        t0 = time.perf_counter()
        try:
            made = make()
        except ImportError as exc:
            made = None
            print(f"  {name}: not installed ({exc})", file=sys.stderr)
        except Exception as exc:  # a peer failing is reported, not fatal
            made = None
            print(f"  {name} failed at N={n}: {exc!r}", file=sys.stderr)
        if made is None:
            row["skipped"].append(name)
            continue
        loop, lag = made
        row["setup_s"][name] = row["build_s"].get(name, time.perf_counter() - t0)
        row["same"][name] = check(loop, expected, lag, exact)
        loops[name] = loop
    steps = args.steps or max(20, int(2_000_000 / n))
    cpu = args.clock == "cpu"
    row["rate"] = interleaved({k: v.run for k, v in loops.items()}, steps, args.repeats, cpu)
    row["record_cost"] = record_cost(n, steps, args.repeats, cpu)
    streamed, gathered = bytes_per_step(net)
    row["bytes"] = (streamed, gathered)
    if streamed >= 8 << 20:
        row["bandwidth"] = {"DRAM": dram, "cache": copy_bandwidth(streamed)}
    return row


def record_cost(n: int, steps: int, repeats: int, cpu: bool) -> float | None:
    """1 - (steps/s recording pop.act every tick) / (steps/s without), default backend."""
    plain, rec = build_backend(n, "compiled"), build_backend(n, "compiled", record=True)
    if plain is None or rec is None:
        plain, rec = build_backend(n, "numpy"), build_backend(n, "numpy", record=True)
    assert plain is not None and rec is not None
    with tempfile.TemporaryDirectory() as d:
        recorder = make_recorder(rec[0], f"{d}/bench_{n}.h5")
        recorder.open()
        r = interleaved({"plain": neurosim_loop(plain[0]).run,
                         "rec": neurosim_loop(rec[0], recorder).run}, steps, repeats, cpu)
        recorder.close()
    return 1 - r["rec"] / r["plain"]


def report(row: dict, threads: int, clock: str) -> str:
    r = row["rate"]
    per = "per CPU second (threaded: per second)" if clock == "cpu" else "per second"
    lines = [f"N={row['N']:,} ({2 * row['N']:,} cells, {row['synapses']:,} synapses): "
             f"steps {per}, median of interleaved repeats"]
    for name, rate in r.items():
        extra = f"   x floor {rate / r['floor']:5.2f}" if "floor" in r else ""
        lines.append(f"  {name:14s} {rate:>12,.0f}{extra}   result {row['same'][name]:8s} "
                     f"set-up {row['setup_s'][name]:6.2f} s")
    if row["skipped"]:
        lines.append(f"  not run: {', '.join(row['skipped'])}")
    ratios = []
    for base in ("numba", "annarchy", "floor", "numpy"):
        if "compiled" in r and base in r:
            ratios.append(f"compiled/{base} {r['compiled'] / r[base]:.2f}")
    for t in (f"{threads}t",) if threads > 1 else ():
        for a, b in ((f"compiled {t}", f"numba {t}"), (f"compiled {t}", f"annarchy {t}"),
                     (f"compiled {t}", "compiled")):
            if a in r and b in r:
                ratios.append(f"{a}/{b} {r[a] / r[b]:.2f}")
    if ratios:
        lines.append("  ratios: " + "  ".join(ratios))
    builds = "  ".join(f"{k} {v:.3f} s" for k, v in row["build_s"].items())
    lines.append(f"  build: {builds};  recording pop.act every tick costs "
                 f"{100 * row['record_cost']:.1f} % of the steps/s")
    streamed, gathered = row["bytes"]
    for kind, bw in row.get("bandwidth", {}).items():
        for label, nbytes in (("streamed", streamed), ("streamed + gathers", streamed + gathered)):
            bound = bw / nbytes
            of = ", ".join(f"{k} at {100 * v / bound:.0f} %" for k, v in r.items()
                           if k.startswith("compiled"))
            of = f": {of}" if of else ""
            lines.append(f"  {kind} bound ({bw / 1e9:.1f} GB/s copy, {label} "
                         f"{nbytes / 1e6:.1f} MB/step): {bound:,.0f} steps/s{of}")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10000])
    ap.add_argument("--steps", type=int, default=0,
                    help="steps of the warm-up run (default: by size); repeats last >= 0.2 s")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--threads", type=int, default=1,
                    help="also run the threaded variants (compiled, numba, ANNarchy)")
    ap.add_argument("--peers", nargs="*", default=list(PEERS), choices=list(PEERS))
    ap.add_argument("--clock", choices=["wall", "cpu"], default="wall",
                    help="cpu: time single-threaded runs by the process's CPU time, which "
                         "the other processes of a loaded machine disturb less")
    args = ap.parse_args(argv)
    build_backend(10, "numpy")  # the first build imports the types: keep it out of the figures
    dram = copy_bandwidth(400_000_000)
    print(f"numpy copy of 200 MB: {dram / 1e9:.1f} GB/s (read + write)", flush=True)
    rows = []
    for n in args.sizes:
        row = bench_size(n, args, dram)
        rows.append(row)
        print(report(row, args.threads, args.clock), flush=True)
    return rows


if __name__ == "__main__":
    main()
