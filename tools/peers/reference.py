"""Reference loops over neurosim's own matrix, and the memory-bandwidth bound of a step.

The engine network (tools/bench_engine.py) is a constant drive group and a population of N
linear-threshold cells with persistence ``DECAY``, coupled by one fused CSR product over the
pool's ``act``. neurosim's tick is, per pop cell i (docs/design.md §3)::

    v_i <- DECAY * v_i + e_i              (e: the ring slot, summed last tick)
    a_i <- v_i if v_i >= 0 else 0
    e   <- M @ act                        (fresh sum from 0, the row's terms in CSR order)

(the ``- inh_in`` of the membrane subtracts 0.0, an exact no-op). Both loops here do exactly
that, over the very matrix neurosim built (``built.propagation``), in the same order of
operations, so their ``act`` must equal neurosim's bit for bit after any number of steps:
the benchmark checks the engine with them.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse._sparsetools import csr_matvec

try:
    from numba import prange
except ImportError:  # then numba_loop raises ImportError; the floor needs no numba
    prange = range

DECAY = 0.9
DRIVE = 0.05


@dataclass
class Net:
    """The engine network as neurosim built it: the fused matrix and where the groups are."""

    matrix: sp.csr_matrix  # (N pop rows) x (C columns of act from col0)
    col0: int
    n_cells: int
    pop: slice  # the pop's cells in the pool
    drive: slice  # the drive's cells in the pool

    @classmethod
    def of(cls, built) -> Net:
        """Take the one fused product of a built engine network (its only linear block)."""
        (block,) = built.propagation
        (term,) = block.terms
        pop, drive = built.groups["pop"].cells, built.groups["drive"].cells
        # the product's rows are the pop's excitatory inputs, and only those
        assert term.row0 == pop.start and term.matrix.shape[0] == pop.stop - pop.start
        return cls(term.matrix, term.col0, built.n_cells, pop, drive)

    @property
    def n(self) -> int:
        """Cells of the population, N."""
        return self.pop.stop - self.pop.start

    @property
    def recurrent(self) -> sp.csr_matrix:
        """The pop -> pop part of the matrix (what a peer simulator is given)."""
        lo = self.pop.start - self.col0
        return self.matrix[:, lo:lo + self.n].tocsr()


class Loop:
    """A reference run: ``run(steps)`` advances it, ``act()`` is the population's output."""

    def __init__(self, run: Callable[[int], None], act: Callable[[], np.ndarray]):
        self.run = run
        self.act = act


def floor(net: Net) -> Loop:
    """The numpy + scipy floor: four in-place calls per step, scipy's CSR kernel for M @ act."""
    m = net.matrix
    n_row, n_col = m.shape
    indptr, indices, data = m.indptr, m.indices, m.data
    act = np.zeros(net.n_cells)
    act[net.drive] = DRIVE
    x = act[net.col0:net.col0 + n_col]
    a = act[net.pop]
    v = np.zeros(net.n)
    e = np.zeros(net.n)

    def run(steps: int) -> None:
        for _ in range(steps):
            np.multiply(v, DECAY, out=v)
            np.add(v, e, out=v)
            np.maximum(v, 0.0, out=a)
            e.fill(0.0)
            csr_matvec(n_row, n_col, indptr, indices, data, x, e)

    return Loop(run, lambda: a.copy())


def _kernel(steps, v, e, a, x, indptr, indices, data, decay):
    n = v.size
    for _ in range(steps):
        for i in range(n):
            vi = v[i] * decay + e[i]
            v[i] = vi
            a[i] = vi if vi >= 0.0 else 0.0
        for i in range(n):
            s = 0.0
            for j in range(indptr[i], indptr[i + 1]):
                s += data[j] * x[indices[j]]
            e[i] = s


def _parallel_kernel(steps, v, e, a, x, indptr, indices, data, decay):
    n = v.size
    for _ in range(steps):
        for i in prange(n):
            vi = v[i] * decay + e[i]
            v[i] = vi
            a[i] = vi if vi >= 0.0 else 0.0
        for i in prange(n):  # rows are independent: the same sums, in the same order
            s = 0.0
            for j in range(indptr[i], indptr[i + 1]):
                s += data[j] * x[indices[j]]
            e[i] = s


def numba_loop(net: Net, threads: int = 1) -> Loop:
    """The whole loop hand-written in numba (one call runs all steps); ``threads > 1``: prange.

    The CSR index arrays are handed over as unsigned integers: numba wraps negative indices
    around (a test and a select per access) unless the index type is unsigned, which halves
    the speed of the inner loop with scipy's int32 (1.9x at N = 1000 on this machine).
    ``a`` and ``x`` are views of one ``act`` array, as neurosim's pool. Raises ImportError
    without numba.
    """
    import numba

    if threads > 1:
        numba.set_num_threads(threads)
        kernel = numba.njit(parallel=True)(_parallel_kernel)
    else:
        kernel = numba.njit(_kernel)
    m = net.matrix
    act = np.zeros(net.n_cells)
    act[net.drive] = DRIVE
    a = act[net.pop]
    v = np.zeros(net.n)
    e = np.zeros(net.n)
    args = (v, e, a, act[net.col0:net.col0 + m.shape[1]], m.indptr.astype(np.uint32),
            m.indices.astype(np.uint32), m.data, DECAY)
    kernel(0, *args)  # compile now, outside the timing

    def run(steps: int) -> None:
        kernel(steps, *args)

    return Loop(run, lambda: a.copy())


def bytes_per_step(net: Net) -> tuple[int, int]:
    """Return (streamed, gathered) bytes one step touches.

    streamed: the CSR arrays (data, indices, indptr) read once, and the state (v read and
    written, e read and written, act written); gathered: the ``act`` entry each synapse reads
    (8 bytes per synapse; from cache when ``act`` fits there, as it does up to N ~ 100k).
    """
    m = net.matrix
    csr = m.data.nbytes + m.indices.nbytes + m.indptr.nbytes
    state = 5 * 8 * net.n
    return csr + state, 8 * m.nnz


def copy_bandwidth(nbytes: int) -> float:
    """Return bytes/s of a numpy copy whose source and destination take ``nbytes`` together.

    Read and write are both counted; best of several copies. Of a 200 MB array (400 MB
    together) it is the machine's memory (DRAM) stream bandwidth; of a copy the size of a
    step's streamed bytes, the bandwidth of the cache that holds them.
    """
    src = np.ones(max(1, nbytes // 16))
    dst = np.empty_like(src)
    best = np.inf
    for _ in range(int(np.clip(4e9 / nbytes, 10, 200))):
        t0 = time.perf_counter()
        np.copyto(dst, src)
        best = min(best, time.perf_counter() - t0)
    return 2 * src.nbytes / best
