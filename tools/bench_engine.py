"""Engine benchmark: the reference network of docs/design.md §8 against the numpy floor and peers.

N leaky rate neurons (IQR linear threshold with persistence, i.e. v <- p*v + W@a + I,
a = max(v, 0)), a sparse random recurrent W with fan-in k = min(100, N/10), and a constant
drive. neurosim runs the YAML system below; the floor is a hand-written numpy + scipy loop over
the *same* matrix (taken from neurosim's build), and the two final states are compared so the
benchmark also checks that both computed the same thing. Nengo, Brian2, ANNarchy and a numba
loop run when installed (``pip install -e '.[bench]'``).

Usage::

    python tools/bench_engine.py [--sizes 100 1000 10000 100000] [--steps S] [--repeats R]
"""

from __future__ import annotations

import argparse
import gc
import statistics
import sys
import time
import tracemalloc

import numpy as np

import neurosim
from neurosim.build import build
from neurosim.simulator import Simulator

DECAY = 0.9
DRIVE = 0.05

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


def system_text(n: int, record: bool = False) -> str:
    k = max(1, min(100, n // 10))
    return SYSTEM.format(n=n, k=k, w=0.05 / k, decay=DECAY, drive=DRIVE,
                         record="{pop: [act]}" if record else "{}")


def steps_per_s(step, steps: int, repeats: int) -> float:
    rates = []
    for _ in range(repeats):
        gc.collect()
        t0 = time.perf_counter()
        step(steps)
        rates.append(steps / (time.perf_counter() - t0))
    return statistics.median(rates)


def bench_neurosim(n, steps, repeats, record=False, tmpdir=None):
    t0 = time.perf_counter()
    tracemalloc.start()
    spec = neurosim.loads(system_text(n, record))
    built = build(spec)
    sim = Simulator(built)
    build_s = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rec = None
    if record:
        from neurosim.runner import make_recorder

        rec = make_recorder(built, f"{tmpdir}/bench_{n}.h5")
        rec.open()
    sim.run(10, rec)  # warm up
    rate = steps_per_s(lambda s: sim.run(s, rec), steps, repeats)
    if rec is not None:
        rec.close()
    return rate, build_s, peak / 2**20, sim


def floor_loop(sim: Simulator, n: int):
    """The numpy + scipy floor over neurosim's own matrix and state (same arithmetic order)."""
    import scipy.sparse as sp

    c = sim.built.connections["recurrent"]
    W = sp.csr_matrix((c.weight0 * c.gain, (c.post, c.pre)), shape=(n, n))
    W.sum_duplicates()
    drive = np.full(n, DRIVE)
    v = np.zeros(n)
    a = np.zeros(n)

    def run(steps):
        nonlocal v, a
        for _ in range(steps):
            v *= DECAY
            v += W @ a
            v += drive
            np.maximum(v, 0.0, out=a)

    return run, W, lambda: a


def numba_loop(W, n):
    import numba

    indptr, indices, data = W.indptr, W.indices, W.data

    @numba.njit(cache=False, fastmath=False)
    def kernel(steps, v, a, indptr, indices, data, decay, drive):
        tmp = np.empty_like(v)
        for _ in range(steps):
            for i in range(v.size):
                s = 0.0
                for j in range(indptr[i], indptr[i + 1]):
                    s += data[j] * a[indices[j]]
                tmp[i] = s
            for i in range(v.size):
                v[i] = v[i] * decay + tmp[i] + drive
                a[i] = v[i] if v[i] > 0 else 0.0

    v, a = np.zeros(n), np.zeros(n)
    kernel(1, v, a, indptr, indices, data, DECAY, DRIVE)
    return lambda steps: kernel(steps, v, a, indptr, indices, data, DECAY, DRIVE)


def nengo_loop(W, n):
    """The same network in Nengo: RectifiedLinear rate neurons (gain 1, bias 0, so the rate is
    max(J, 0)), J the output of the discrete filter v(t) = decay v(t-1) + u(t) applied to the
    recurrent sparse transform and the drive: Nengo's native form of the leaky rate unit."""
    import nengo

    filt = nengo.synapses.LinearFilter([1.0], [1.0, -DECAY], analog=False)
    with nengo.Network(seed=1) as net:
        pop = nengo.Ensemble(n, 1, neuron_type=nengo.RectifiedLinear(), gain=np.ones(n),
                             bias=np.zeros(n))
        drive = nengo.Node(np.full(n, DRIVE))
        nengo.Connection(drive, pop.neurons, synapse=filt)
        nengo.Connection(pop.neurons, pop.neurons, synapse=filt,
                         transform=nengo.transforms.Sparse((n, n), init=W.tocoo()))
    sim = nengo.Simulator(net, dt=1.0, progress_bar=False, optimize=True)
    return lambda steps: sim.run_steps(steps)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10000, 100000])
    ap.add_argument("--steps", type=int, default=0, help="steps per repeat (default: by size)")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    import tempfile

    tmp = tempfile.mkdtemp()
    rows = []
    for n in args.sizes:
        steps = args.steps or max(20, int(2_000_000 / n))
        rate, build_s, peak, sim = bench_neurosim(n, steps, args.repeats)
        floor, W, floor_act = floor_loop(sim, n)
        floor_rate = steps_per_s(floor, steps, args.repeats)
        # correctness: run both from zero for 50 steps and compare
        check = Simulator(build(neurosim.loads(system_text(n))))
        check.run(51)  # neurosim's tick 0 only loads the drive; the floor adds it at once
        f2, _, f2_act = floor_loop(check, n)
        f2(50)
        same = np.allclose(check.built.groups["pop"].states["act"], f2_act(), rtol=1e-9,
                           atol=1e-12)
        rec_rate, *_ = bench_neurosim(n, steps, args.repeats, record=True, tmpdir=tmp)
        row = {"N": n, "synapses": W.nnz, "neurosim": rate, "floor": floor_rate,
               "ratio": rate / floor_rate, "build_s": build_s, "peak_MiB": peak,
               "record_cost": 1 - rec_rate / rate, "same_result": same}
        for name, make in (("numba", numba_loop), ("nengo", nengo_loop)):
            try:
                row[name] = steps_per_s(make(W, n), steps, args.repeats)
            except ImportError:
                row[name] = None
            except Exception as exc:  # a peer failing is reported, not fatal
                print(f"{name} failed at N={n}: {exc}", file=sys.stderr)
                row[name] = None
        rows.append(row)
        print(_fmt(row), flush=True)
    return rows


def _fmt(r):
    peers = "  ".join(f"{k} {r[k]:>10,.0f}/s" for k in ("numba", "nengo") if r.get(k))
    return (f"N={r['N']:>7,} syn={r['synapses']:>10,}  neurosim {r['neurosim']:>10,.0f}/s  "
            f"floor {r['floor']:>10,.0f}/s  ratio {r['ratio']:5.2f}  build {r['build_s']:6.3f}s  "
            f"peak {r['peak_MiB']:7.1f} MiB  recording {100 * r['record_cost']:5.1f}%  "
            f"same={r['same_result']}  {peers}")


if __name__ == "__main__":
    main()
