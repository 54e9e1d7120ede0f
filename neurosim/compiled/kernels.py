"""The compiled tick: one interpreter kernel over a program of instructions (docs/design.md §3).

A program is a table: row r of ``code`` is ``[opcode, i1, i2, ...]`` (offsets into the flat
arrays, sizes, flags), row r of ``fpar`` its float parameters; CSR matrices and stimulus
values live in the concatenated arrays ``ptr`` (row pointers), ``col`` (column indices) and
``val`` (values). :func:`run_segment` executes rows ``lo:hi`` for tick ``t``;
:func:`run_stretch` runs whole ticks of a module-free system and records the due rows. One
kernel serves every system, so it compiles once per machine (numba's on-disk cache).

The arrays: ``pool`` (every group state, :mod:`neurosim.build.layout`), ``ring`` (the input
ring, flat: slot s starts at ``s * slot``), ``modout`` (module outputs into groups) and
``rand`` (this tick's uniform draws of the groups with a probability mask, drawn by numpy
before the segment runs, from the groups' own streams).

Every instruction does the numpy operations of the operation it replaces, in the same order,
element by element: IEEE arithmetic without fast-math gives the same bits. An instruction that
must fail (``1/(1 - mod_in)`` at mod_in = 1, a non-finite state) returns its row before it
writes anything, and the caller raises the numpy operation's error.
"""

from __future__ import annotations

import numpy as np

from .jit import jit

# opcodes (column 0 of a program row) and what the other columns hold
COPY = 1  # off, n: pool[off:off+n] = ring slot (t mod R)[off:off+n] (ReadInputs)
CLEAR = 2  # off, n: ring slot (t mod R)[off:off+n] = 0
ADD = 3  # dst, src, n: pool[dst:dst+n] += modout[src:src+n] (module outputs into exc_in)
LINEAR_THRESHOLD = 10  # e, i, v, a, n, rand, flags | fpar: gE, gI, prs, vm_min, vm_max, th, 1-P
INTEGRATE_FIRE = 11  # as LINEAR_THRESHOLD | fpar[7]: spike height, fpar[8]: reset drop
RANDOM_SPIKE = 12  # a, n, rand, flags | fpar[0]: amplitude, fpar[6]: 1-P
PYRAMIDAL = 13  # e, i, m, v, a, shunt, backprop, n | fpar: prs, threshold, reset
STIMULUS = 20  # act, n, values (into val), first, last (-1: none), every, mode (0/1/2)
GUARD = 21  # n: the sum of pool[0:n] must be finite
CSR = 30  # p0, e0, rows, y0, x0, lag: ring slot (t+lag) mod R [y0:] += M @ pool[x0:]

WIDTH = 10  # columns of ``code``
FWIDTH = 10  # columns of ``fpar``

# flags of the firing types: clip on; P == 0 (the mask silences every cell)
CLIP, NEVER = 1, 2
CLAMP, ADD_TO, MULTIPLY = 0, 1, 2


@jit
def _membrane(pool: np.ndarray, e: int, i: int, v: int, n: int, clip: bool,
              f: np.ndarray) -> None:
    """Membrane: v ← persistence·v + gE·E − gI·I, clipped; gE·E, gI·I written back (§2.1).

    A multiplication by 1 is exact, so the numpy path's skipping of it changes no bit.
    """
    ge, gi, prs, lo, hi = f[0], f[1], f[2], f[3], f[4]
    for j in range(n):
        x_e = pool[e + j] * ge
        x_i = pool[i + j] * gi
        pool[e + j] = x_e
        pool[i + j] = x_i
        x = pool[v + j] * prs + x_e - x_i
        if clip:  # np.maximum, then np.minimum: NaN and the sign of zero are kept
            if x < lo:
                x = lo
            if x > hi:
                x = hi
        pool[v + j] = x


@jit
def _fires(x: float, rand: np.ndarray, r: int, flags: int, th: float, cut: float) -> bool:
    """[v ≥ threshold] and IQR's mask [u ≥ 1 − P] (no mask when r < 0; none fire at P = 0)."""
    if flags & NEVER or not x >= th:
        return False
    return r < 0 or rand[r] >= cut


@jit
def _csr_add(ptr: np.ndarray, col: np.ndarray, val: np.ndarray, c: np.ndarray,
             pool: np.ndarray, y: np.ndarray, y0: int) -> None:
    """y[y0 + i] += Σ_k val[k]·x[col[k]] over row i, summed from y[y0 + i] in row order.

    The order of scipy's ``csr_matvec``, which the numpy path calls: the same bits. A row's
    sum is one chain of dependent additions, whose latency, not memory, bounds the loop, so
    four rows are summed side by side (each still in its own order) over their common length.
    """
    p0, e0, rows, x0 = c[1], c[2], c[3], c[5]
    i = 0
    while i + 4 <= rows:
        a0, a1 = e0 + ptr[p0 + i], e0 + ptr[p0 + i + 1]
        a2, a3, a4 = e0 + ptr[p0 + i + 2], e0 + ptr[p0 + i + 3], e0 + ptr[p0 + i + 4]
        common = min(a1 - a0, a2 - a1, a3 - a2, a4 - a3)
        s0, s1, s2, s3 = y[y0 + i], y[y0 + i + 1], y[y0 + i + 2], y[y0 + i + 3]
        for k in range(common):
            s0 += val[a0 + k] * pool[x0 + col[a0 + k]]
            s1 += val[a1 + k] * pool[x0 + col[a1 + k]]
            s2 += val[a2 + k] * pool[x0 + col[a2 + k]]
            s3 += val[a3 + k] * pool[x0 + col[a3 + k]]
        for k in range(a0 + common, a1):
            s0 += val[k] * pool[x0 + col[k]]
        for k in range(a1 + common, a2):
            s1 += val[k] * pool[x0 + col[k]]
        for k in range(a2 + common, a3):
            s2 += val[k] * pool[x0 + col[k]]
        for k in range(a3 + common, a4):
            s3 += val[k] * pool[x0 + col[k]]
        y[y0 + i], y[y0 + i + 1], y[y0 + i + 2], y[y0 + i + 3] = s0, s1, s2, s3
        i += 4
    for r in range(i, rows):
        s = y[y0 + r]
        for k in range(e0 + ptr[p0 + r], e0 + ptr[p0 + r + 1]):
            s += val[k] * pool[x0 + col[k]]
        y[y0 + r] = s


@jit
def _row(code: np.ndarray, fpar: np.ndarray, ptr: np.ndarray, col: np.ndarray,
         val: np.ndarray, pool: np.ndarray, ring: np.ndarray, modout: np.ndarray,
         rand: np.ndarray, slot: int, depth: int, r: int, t: int) -> bool:
    """Execute program row ``r`` at tick ``t``; False when it must fail (nothing written)."""
    c = code[r]
    f = fpar[r]
    op = c[0]
    base = (t % depth) * slot
    if op == COPY:
        off, n = c[1], c[2]
        for j in range(n):
            pool[off + j] = ring[base + off + j]
    elif op == CLEAR:
        off, n = c[1], c[2]
        for j in range(n):
            ring[base + off + j] = 0.0
    elif op == ADD:
        dst, src, n = c[1], c[2], c[3]
        for j in range(n):
            pool[dst + j] = pool[dst + j] + modout[src + j]
    elif op == LINEAR_THRESHOLD or op == INTEGRATE_FIRE:
        e, i, v, a, n, rr, flags = c[1], c[2], c[3], c[4], c[5], c[6], c[7]
        _membrane(pool, e, i, v, n, flags & CLIP != 0, f)
        th, cut, height, drop = f[5], f[6], f[7], f[8]
        for j in range(n):
            x = pool[v + j]
            if _fires(x, rand, rr + j if rr >= 0 else -1, flags, th, cut):
                if op == LINEAR_THRESHOLD:  # a = v where it fires (copyto(where=))
                    pool[a + j] = x
                else:  # a spike of its height; the subtractive reset after the clip
                    pool[a + j] = height
                    if drop != 0.0:
                        pool[v + j] = x - drop
            else:
                pool[a + j] = 0.0
    elif op == RANDOM_SPIKE:
        a, n, rr, flags, amp, cut = c[1], c[2], c[3], c[4], f[0], f[6]
        for j in range(n):
            if not flags & NEVER and (rr < 0 or rand[rr + j] >= cut):
                pool[a + j] = amp
            else:
                pool[a + j] = 0.0
    elif op == PYRAMIDAL:
        e, i, m, v, a, sh, bp, n = c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8]
        prs, th, drop = f[0], f[1], f[2]
        for j in range(n):  # checked before anything is written
            if 1.0 - pool[m + j] == 0.0:
                return False
        for j in range(n):
            pool[bp + j] = pool[a + j]  # backprop(t) = a(t-1)
            x = pool[v + j] * prs + pool[e + j] - pool[i + j]
            fire = x >= th
            pool[a + j] = 1.0 if fire else 0.0
            if fire and drop != 0.0:
                x = x - drop
            pool[v + j] = x
            pool[sh + j] = 1.0 / (1.0 - pool[m + j])
    elif op == STIMULUS:
        a, n, vo, first, last, every, mode = c[1], c[2], c[3], c[4], c[5], c[6], c[7]
        if t >= first and (last < 0 or t <= last) and (t - first) % every == 0:
            for j in range(n):
                if mode == CLAMP:
                    pool[a + j] = val[vo + j]
                elif mode == ADD_TO:
                    pool[a + j] = pool[a + j] + val[vo + j]
                else:
                    pool[a + j] = pool[a + j] * val[vo + j]
    elif op == GUARD:
        s = 0.0
        for j in range(c[1]):
            s += pool[j]
        if not np.isfinite(s):
            return False
    elif op == CSR:
        _csr_add(ptr, col, val, c, pool, ring, ((t + c[6]) % depth) * slot + c[4])
    return True


@jit
def run_segment(code: np.ndarray, fpar: np.ndarray, ptr: np.ndarray, col: np.ndarray,
                val: np.ndarray, pool: np.ndarray, ring: np.ndarray, modout: np.ndarray,
                rand: np.ndarray, slot: int, depth: int, lo: int, hi: int, t: int) -> int:
    """Execute program rows ``lo:hi`` at tick ``t``; return -1, or the row that must fail.

    The rows before a failing one have run, as the operations before a failing one have on
    the numpy path: the caller raises that row's error from the same state.
    """
    for r in range(lo, hi):
        if not _row(code, fpar, ptr, col, val, pool, ring, modout, rand, slot, depth, r, t):
            return r
    return -1


@jit
def run_stretch(code: np.ndarray, fpar: np.ndarray, ptr: np.ndarray, col: np.ndarray,
                val: np.ndarray, pool: np.ndarray, ring: np.ndarray, modout: np.ndarray,
                rand: np.ndarray, slot: int, depth: int, starts: np.ndarray, t0: int, n: int,
                every: int, gather: np.ndarray, rows: np.ndarray, ticks: np.ndarray,
                fail: np.ndarray) -> int:
    """Run ticks t0 .. t0+n-1 of a module-free system; record the due rows.

    ``starts[k]:starts[k+1]`` are the program rows of cycle position k. At a tick with
    t mod every == 0 (every > 0) the row ``pool[gather]`` goes to ``rows`` and t to
    ``ticks``. Returns the number of rows recorded; when a row must fail, ``fail`` gets its
    tick and program row and the count of rows recorded before it is returned.
    """
    cycle = starts.shape[0] - 1
    m = 0
    for k in range(n):
        t = t0 + k
        p = t % cycle
        for r in range(starts[p], starts[p + 1]):
            if not _row(code, fpar, ptr, col, val, pool, ring, modout, rand, slot, depth, r, t):
                fail[0] = t
                fail[1] = r
                return m
        if every > 0 and t % every == 0:
            for j in range(gather.shape[0]):
                rows[m, j] = pool[gather[j]]
            ticks[m] = t
            m += 1
    return m
