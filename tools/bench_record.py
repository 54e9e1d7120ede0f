"""Benchmark of neurosim.record.Recorder.record: microseconds per recorded row.

For each N: (1) copy: record() alone with flushes excluded (huge flush interval, rows counted
until the first block boundary); (2) sync: record() + gzip + write, averaged over the run;
(3) background: same in the default background mode, end to end (writer may throttle);
(4) sim: a 10%-active rate network step (sparse W, 100 synapses/neuron) per tick, with and
without background recording of its act -> overhead in % of tick time.
"""
import os
import tempfile
import time

import numpy as np
import scipy.sparse as sp

from neurosim.record import Recorder, Series


def make_net(N, rng):
    k = min(N, 100)
    indices = rng.integers(0, N, size=N * k)
    data = ((rng.random(N * k) - 0.5) * 0.3).astype(np.float64)
    return sp.csr_matrix((data, indices, np.arange(0, N * k + 1, k)), shape=(N, N))


def run(N, T, mode, sim, tmp):
    rng = np.random.default_rng(0)
    act = np.zeros(N, dtype=np.float64)
    vm = np.zeros(N, dtype=np.float64)
    W = make_net(N, rng) if sim else None
    noise = rng.standard_normal((64, N))
    rec = None
    if mode is not None:
        rec = Recorder(os.path.join(tmp, f"b{N}.h5"), {"system_name": "bench"},
                       [Series("groups/g/act", act)], background=(mode == "bg"))
        rec.open()
    t0 = time.perf_counter()
    for t in range(T):
        if sim:
            vm *= 0.9
            vm += W @ act
            vm += noise[t % 64]
            np.maximum(vm - 1.0, 0.0, out=act)
            np.minimum(act, 1.0, out=act)
        else:
            act[t % N] = t  # cheap change so rows differ
        if rec is not None:
            rec.record(t)
    if rec is not None:
        rec.flush()
    dt = time.perf_counter() - t0
    if rec is not None:
        rec.close()
    return dt / T * 1e6


def copy_only(N, tmp):
    act = np.random.default_rng(0).random(N)
    rec = Recorder(os.path.join(tmp, "c.h5"), {}, [Series("groups/g/act", act)],
                   flush_seconds=1e9, background=False)
    rec.open()
    n = rec.block_rows - 1  # stay below the first flush
    reps = max(1, 20000 // n)
    best = 1e9
    for _ in range(reps):
        t0 = time.perf_counter()
        for t in range(n):
            rec.record(t)
        best = min(best, (time.perf_counter() - t0) / n)
        rec._n = 0  # rewind the block (benchmark only)
    rec.close()
    return best * 1e6


with tempfile.TemporaryDirectory() as tmp:
    print(f"{'N':>7} {'copy':>8} {'sync':>9} {'bg e2e':>9} {'tick':>9} {'tick+rec':>9} "
          f"{'ovh':>6} {'tick+sync':>9} {'ovh':>6}")
    for N in (100, 1000, 10_000, 100_000):
        T = {100: 30000, 1000: 20000, 10_000: 3000, 100_000: 300}[N]
        c = copy_only(N, tmp)
        s = run(N, T, "sync", False, tmp) - run(N, T, None, False, tmp)
        b = run(N, T, "bg", False, tmp) - run(N, T, None, False, tmp)
        base = run(N, T, None, True, tmp)
        withrec = run(N, T, "bg", True, tmp)
        withsync = run(N, T, "sync", True, tmp)
        print(f"{N:>7} {c:8.2f} {s:9.1f} {b:9.1f} {base:9.1f} {withrec:9.1f} "
              f"{100*(withrec/base-1):5.1f}%"
              f" {withsync:9.1f} {100*(withsync/base-1):5.1f}%", flush=True)
