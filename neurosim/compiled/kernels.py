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
before the segment runs, from the groups' own streams) and ``fire`` (a boolean scratch array
as long as the largest group batch).

Every instruction does the numpy operations of the operation it replaces, in the same order,
element by element: IEEE arithmetic without fast-math gives the same bits. An instruction that
must fail (``1/(1 - mod_in)`` at mod_in = 1, a non-finite state) returns its row before it
writes anything, and the caller raises the numpy operation's error.
"""

from __future__ import annotations

import numpy as np

from .jit import jit, prange

# opcodes (column 0 of a program row) and what the other columns hold
COPY = 1  # off, n: pool[off:off+n] = ring slot (t mod R)[off:off+n] (ReadInputs)
CLEAR = 2  # off, n: ring slot (t mod R)[off:off+n] = 0
ADD = 3  # dst, src, n: pool[dst:dst+n] += modout[src:src+n] (module outputs into exc_in)
MOVE = 4  # off, n: COPY, then CLEAR, of the same cells, in one pass
LINEAR_THRESHOLD = 10  # e, i, v, a, n, rand, flags | fpar: gE, gI, prs, vm_min, vm_max, th, 1-P
INTEGRATE_FIRE = 11  # as LINEAR_THRESHOLD | fpar[7]: spike height, fpar[8]: reset drop
RANDOM_SPIKE = 12  # a, n, rand, flags | fpar[0]: amplitude, fpar[6]: 1-P
PYRAMIDAL = 13  # e, i, m, v, a, shunt, backprop, n | fpar: prs, threshold, reset
SIGMOID_PRE = 14  # e, i, v, a, n, flags | fpar: gE, gI, prs, vm_min, vm_max, midpoint, k
SIGMOID_POST = 15  # a, n: a = ½(1 + a), after numpy's tanh(a) (see backend._split_sigmoid)
STIMULUS = 20  # act, n, values (into val), first, last (-1: none), every, mode (0/1/2)
GUARD = 21  # n: the sum of pool[0:n] must be finite
CSR = 30  # p0, r0, rows, y0, x0, lag, in val, threads: ring slot (t+lag) mod R [y0:] +=
#            M @ x[x0:], x the pool, or val when ``in val`` (a learning connection's outputs);
#            when ``threads``, run by run_csr_threads instead, its rows split over threads
LEARN = 31  # n, pre, post, delay, src, size, D, hist, w, out, rule, flags | lr, decay, lo, hi
#             (see _learn)
HEBBIAN, SHUNT = 0, 1  # the rules of LEARN
HAS_MIN, HAS_MAX, DECAY = 1, 2, 4  # its flags

WIDTH = 13  # columns of ``code``
FWIDTH = 10  # columns of ``fpar``

# flags of the firing types: clip on; P == 0 (the mask silences every cell)
CLIP, NEVER = 1, 2
CLAMP, ADD_TO, MULTIPLY = 0, 1, 2


@jit
def _membrane(e: np.ndarray, i: np.ndarray, v: np.ndarray, clip: bool, f: np.ndarray) -> None:
    """Membrane: v ← persistence·v + gE·E − gI·I, clipped; gE·E, gI·I written back (§2.1).

    A multiplication by 1 is exact, so the numpy path's skipping of it changes no bit.
    """
    ge, gi, prs, lo, hi = f[0], f[1], f[2], f[3], f[4]
    for j in range(v.size):
        x_e = e[j] * ge
        x_i = i[j] * gi
        e[j] = x_e
        i[j] = x_i
        x = v[j] * prs + x_e - x_i
        if clip:  # np.maximum, then np.minimum: NaN and the sign of zero are kept
            if x < lo:
                x = lo
            if x > hi:
                x = hi
        v[j] = x


@jit
def _mask(fire: np.ndarray, v: np.ndarray, u: np.ndarray, masked: bool, never: bool,
          th: float, cut: float) -> None:
    """Set fire = [v ≥ threshold] and IQR's mask [u ≥ 1 − P] (if masked; none at P = 0)."""
    for j in range(v.size):
        fire[j] = not never and v[j] >= th and (not masked or u[j] >= cut)


@jit
def _csr_rows(ptr: np.ndarray, col: np.ndarray, val: np.ndarray, c: np.ndarray,
              x: np.ndarray, y: np.ndarray, lo: int, hi: int) -> None:
    """Add rows lo..hi of CSR row ``c``: y[i] += Σ_k val[k]·x[col[k]], from y[i], in order.

    Each row is summed in the order of scipy's ``csr_matvec``, which the numpy path calls:
    the same bits. Only the ``c[3]`` rows with entries are stored: ``ptr[c[1]:]`` their
    first entries (absolute, into ``val``/``col``) and the end, ``ptr[c[2]:]`` their row
    indices; an empty row adds nothing (scipy stores y[i] back unchanged). ``ptr`` is uint64
    and ``col`` uint32: no index needs numba's negative-index wraparound, which halves the
    loop's speed. (Summing four rows side by side, to break the chain of additions, was
    measured slower: the loop is bound by its loads.)
    """
    rp = ptr[c[1]:]
    ri = ptr[c[2]:]
    for i in range(lo, hi):
        s = y[ri[i]]
        for k in range(rp[i], rp[i + 1]):
            s += val[k] * x[col[k]]
        y[ri[i]] = s


@jit
def _csr_operands(c: np.ndarray, val: np.ndarray, pool: np.ndarray, ring: np.ndarray,
                  slot: int, depth: int, t: int) -> tuple[np.ndarray, np.ndarray]:
    """Return (x, y) of CSR row ``c`` at tick ``t``: its source and its ring slot's rows."""
    x = val[c[5]:] if c[7] else pool[c[5]:]
    return x, ring[((t + c[6]) % depth) * slot + c[4]:]


@jit(reassociate=True)
def _sum(x: np.ndarray) -> float:
    """Return Σ x in any order (a NaN or inf anywhere makes it non-finite, as it must)."""
    s = 0.0
    for j in range(x.size):
        s += x[j]
    return s


@jit(parallel=True)
def run_csr_threads(code: np.ndarray, ptr: np.ndarray, col: np.ndarray, val: np.ndarray,
                    pool: np.ndarray, ring: np.ndarray, slot: int, depth: int, r: int,
                    t: int) -> None:
    """Execute CSR row ``r`` at tick ``t`` with its rows split over numba's threads.

    The rows are independent and each is summed in its order: the same bits as one thread.
    A top-level call of its own (from Python, between segments): numba cannot load a cached
    function that calls a parallel one (numba/numba#8578).
    """
    c = code[r]
    x, y = _csr_operands(c, val, pool, ring, slot, depth, t)
    n = c[3]
    parts = min(n, 64)
    for j in prange(parts):
        _csr_rows(ptr, col, val, c, x, y, j * n // parts, (j + 1) * n // parts)


@jit
def _learn(col: np.ndarray, val: np.ndarray, pool: np.ndarray, c: np.ndarray, f: np.ndarray,
           t: int) -> None:
    """Run a learning connection's synapses: x, feedback y, rule, outputs (iqr.md §3.4-3.5).

    ``col`` holds per synapse its pre cell's ``act`` (an absolute pool index), its post cell
    and its delay; ``val`` its weights and outputs and, for delays, the ring of the feedback
    state's last D values (D = 1 + the largest delay): y_s = F_post(t − d_s). The operations
    are those of the numpy types, per synapse and in their order::

        hebbian:  dw = (y·lr)·x [− (w·decay)·y];  w = clip(w + dw);  out = w·x
        shunt:    out = x·y
    """
    n, size, depth = c[1], c[6], c[7]
    pre, post, lag = col[c[2]:c[2] + n], col[c[3]:c[3] + n], col[c[4]:c[4] + n]
    src = pool[c[5]:c[5] + size]
    out = val[c[10]:c[10] + n]
    w = val[c[9]:c[9] + n]
    delayed = c[8] >= 0
    hist = val[c[8]:c[8] + depth * size] if delayed else val[0:0]
    r = t % depth
    if delayed:
        hist[r * size:(r + 1) * size] = src
    rule, flags = c[11], c[12]
    lr, decay, lo, hi = f[0], f[1], f[2], f[3]
    for s in range(n):
        x = pool[pre[s]]
        y = hist[((r - lag[s] + depth) % depth) * size + post[s]] if delayed else src[post[s]]
        if rule == SHUNT:
            out[s] = x * y
            continue
        dw = y * lr
        dw = dw * x
        if flags & DECAY:
            dw = dw - w[s] * decay * y
        ws = w[s] + dw
        if flags & HAS_MIN and ws < lo:  # np.maximum, then np.minimum: NaN kept
            ws = lo
        if flags & HAS_MAX and ws > hi:
            ws = hi
        w[s] = ws
        out[s] = ws * x


@jit
def _row(code: np.ndarray, fpar: np.ndarray, ptr: np.ndarray, col: np.ndarray,
         val: np.ndarray, pool: np.ndarray, ring: np.ndarray, modout: np.ndarray,
         rand: np.ndarray, fire: np.ndarray, slot: int, depth: int, r: int, t: int) -> bool:
    """Execute program row ``r`` at tick ``t``; False when it must fail (nothing written).

    Each operand is taken as a slice first, so the loops index from 0 and need no
    negative-index checks.
    """
    c = code[r]
    f = fpar[r]
    op = c[0]
    base = (t % depth) * slot
    if op == COPY:
        off, n = c[1], c[2]
        pool[off:off + n] = ring[base + off:base + off + n]
    elif op == CLEAR:
        ring[base + c[1]:base + c[1] + c[2]] = 0.0
    elif op == MOVE:
        off, n = c[1], c[2]
        src = ring[base + off:base + off + n]
        pool[off:off + n] = src
        src[:] = 0.0
    elif op == ADD:
        dst, src, n = c[1], c[2], c[3]
        d, m = pool[dst:dst + n], modout[src:src + n]
        for j in range(n):
            d[j] = d[j] + m[j]
    elif op == LINEAR_THRESHOLD or op == INTEGRATE_FIRE:
        n, rr, flags = c[5], c[6], c[7]
        v, a = pool[c[3]:c[3] + n], pool[c[4]:c[4] + n]
        _membrane(pool[c[1]:c[1] + n], pool[c[2]:c[2] + n], v, flags & CLIP != 0, f)
        fired = fire[:n]
        _mask(fired, v, rand[max(rr, 0):max(rr, 0) + n], rr >= 0, flags & NEVER != 0, f[5],
              f[6])
        if op == LINEAR_THRESHOLD:  # a = v where it fires, +0.0 elsewhere (copyto(where=))
            for j in range(n):
                a[j] = v[j] if fired[j] else 0.0
        else:  # a spike of its height; the subtractive reset after the clip
            height, drop = f[7], f[8]
            for j in range(n):
                a[j] = height if fired[j] else 0.0
                if fired[j] and drop != 0.0:
                    v[j] = v[j] - drop
    elif op == SIGMOID_PRE:  # membrane, then a = k·(v − midpoint), as Sigmoid's step
        n = c[5]
        v, a = pool[c[3]:c[3] + n], pool[c[4]:c[4] + n]
        _membrane(pool[c[1]:c[1] + n], pool[c[2]:c[2] + n], v, c[6] & CLIP != 0, f)
        mid, k = f[5], f[6]
        for j in range(n):
            a[j] = (v[j] - mid) * k
    elif op == SIGMOID_POST:
        a = pool[c[1]:c[1] + c[2]]
        for j in range(c[2]):
            a[j] = (a[j] + 1.0) * 0.5
    elif op == RANDOM_SPIKE:
        n, rr, flags, amp = c[2], c[3], c[4], f[0]
        a = pool[c[1]:c[1] + n]
        fired = fire[:n]
        _mask(fired, a, rand[max(rr, 0):max(rr, 0) + n], rr >= 0, flags & NEVER != 0, -np.inf,
              f[6])
        for j in range(n):
            a[j] = amp if fired[j] else 0.0
    elif op == PYRAMIDAL:
        n = c[8]
        e, i, m, v = pool[c[1]:c[1] + n], pool[c[2]:c[2] + n], pool[c[3]:c[3] + n], \
            pool[c[4]:c[4] + n]
        a, sh, bp = pool[c[5]:c[5] + n], pool[c[6]:c[6] + n], pool[c[7]:c[7] + n]
        prs, th, drop = f[0], f[1], f[2]
        for j in range(n):  # checked before anything is written
            if 1.0 - m[j] == 0.0:
                return False
        for j in range(n):
            bp[j] = a[j]  # backprop(t) = a(t-1)
            x = v[j] * prs + e[j] - i[j]
            spike = x >= th
            a[j] = 1.0 if spike else 0.0
            if spike and drop != 0.0:
                x = x - drop
            v[j] = x
            sh[j] = 1.0 / (1.0 - m[j])
    elif op == STIMULUS:
        n, first, last, every, mode = c[2], c[4], c[5], c[6], c[7]
        if t >= first and (last < 0 or t <= last) and (t - first) % every == 0:
            a, x = pool[c[1]:c[1] + n], val[c[3]:c[3] + n]
            for j in range(n):
                if mode == CLAMP:
                    a[j] = x[j]
                elif mode == ADD_TO:
                    a[j] = a[j] + x[j]
                else:
                    a[j] = a[j] * x[j]
    elif op == GUARD:
        if not np.isfinite(_sum(pool[:c[1]])):
            return False
    elif op == CSR:
        x, y = _csr_operands(c, val, pool, ring, slot, depth, t)
        _csr_rows(ptr, col, val, c, x, y, 0, c[3])
    elif op == LEARN:
        _learn(col, val, pool, c, f, t)
    return True


@jit
def run_segment(code: np.ndarray, fpar: np.ndarray, ptr: np.ndarray, col: np.ndarray,
                val: np.ndarray, pool: np.ndarray, ring: np.ndarray, modout: np.ndarray,
                rand: np.ndarray, fire: np.ndarray, slot: int, depth: int, lo: int, hi: int,
                t: int) -> int:
    """Execute program rows ``lo:hi`` at tick ``t``; return -1, or the row that must fail.

    The rows before a failing one have run, as the operations before a failing one have on
    the numpy path: the caller raises that row's error from the same state.
    """
    for r in range(lo, hi):
        if not _row(code, fpar, ptr, col, val, pool, ring, modout, rand, fire, slot, depth, r,
                        t):
            return r
    return -1


@jit
def run_stretch(code: np.ndarray, fpar: np.ndarray, ptr: np.ndarray, col: np.ndarray,
                val: np.ndarray, pool: np.ndarray, ring: np.ndarray, modout: np.ndarray,
                rand: np.ndarray, fire: np.ndarray, slot: int, depth: int, starts: np.ndarray,
                t0: int, n: int,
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
            if not _row(code, fpar, ptr, col, val, pool, ring, modout, rand, fire, slot, depth,
                        r, t):
                fail[0] = t
                fail[1] = r
                return m
        if every > 0 and t % every == 0:
            for j in range(gather.shape[0]):
                rows[m, j] = pool[gather[j]]
            ticks[m] = t
            m += 1
    return m
