"""Connection operations: propagation into the input ring, and learning."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from ..build.connections import Connection, LinearBlock
from .base import Operation, SpecPath, ring, synapses

if TYPE_CHECKING:
    from ..build import Built

_csr_matvec: Callable[..., None] | None
try:  # y += A @ x without allocating; scipy's own kernel behind csr_matrix @ vector
    from scipy.sparse._sparsetools import csr_matvec as _csr_matvec
except ImportError:  # pragma: no cover - very old or very new scipy
    _csr_matvec = None


def _matvec_add(m: sp.csr_matrix) -> Callable[[np.ndarray, np.ndarray], None]:
    """Return ``f(x, y)`` doing ``y += m @ x`` in place."""
    if _csr_matvec is not None:
        n_row, n_col = m.shape
        indptr, indices, data = m.indptr, m.indices, m.data

        def f(x: np.ndarray, y: np.ndarray) -> None:
            _csr_matvec(n_row, n_col, indptr, indices, data, x, y)
    else:  # pragma: no cover
        def f(x: np.ndarray, y: np.ndarray) -> None:
            y += m @ x
    return f


def _ring_rows(built: Built, row0: int, n_rows: int) -> tuple[np.ndarray, ...]:
    """Return the views ``ring[slot].ravel()[row0:row0 + n_rows]``, one per slot."""
    flat = built.rings.reshape(built.rings.shape[0], -1)  # a view: rings is C-contiguous
    return tuple(flat[s, row0:row0 + n_rows] for s in range(flat.shape[0]))


def _connection_path(c: Connection) -> SpecPath:
    return tuple(c.spec._path)


def propagate_linear(built: Built, block: LinearBlock) -> Operation:
    """PropagateLinear / PropagateConnection: linear synapses, one sparse product per delay.

    Each term adds ``matrix @ act[cols]`` into the ring slot the synapses reach,
    (t + 1 + delay) mod R, rows kind-major over the flat slot.
    """
    depth = built.rings.shape[0]
    act = built.act
    terms = []
    for term in block.terms:
        n_rows, n_cols = term.matrix.shape
        x = act[term.col0:term.col0 + n_cols]
        terms.append((1 + term.delay, _matvec_add(term.matrix), x,
                      _ring_rows(built, term.row0, n_rows)))
    if len(terms) == 1 and depth == 1:
        _, f, x, (y,) = terms[0]

        def step(t: int) -> None:
            f(x, y)
    else:
        all_terms = tuple(terms)

        def step(t: int) -> None:
            for lag, f, x, ys in all_terms:
                f(x, ys[(t + lag) % depth])

    conns = [built.connections[n] for n in block.connections]
    if block.fused:
        (term,) = block.terms
        n = len(conns)
        name = f"PropagateLinear(delay {term.delay}: {n} connection{'s' * (n != 1)})"
    else:
        name = f"PropagateConnection({conns[0].name})"
    return Operation(name, "connections", step, frozenset(f"{c.source.name}.act" for c in conns),
                     updates=frozenset(ring(c.target.name) for c in conns),
                     sources=tuple(_connection_path(c) for c in conns), what=("linear", block))


def output_sums(c: Connection) -> list[tuple[int, sp.csr_matrix]]:
    """Return (1 + delay, matrix) per delay: a learning connection's outputs into its target.

    ``matrix`` (target cells × synapses) holds the gains of the synapses of that delay;
    ``matrix @ out`` is what reaches the target's ring slot (t + 1 + delay) mod R.
    """
    sums = []
    for d in np.unique(c.delay):
        sel = c.delay == d
        m = sp.csr_matrix((c.gain[sel], (c.post[sel], np.flatnonzero(sel))),
                          shape=(c.target.size, c.n))
        sums.append((1 + int(d), m))
    return sums


def propagate_connection(built: Built, c: Connection) -> Operation:
    """PropagateConnection: a learning (non-linear) synapse's outputs into the target's ring."""
    syn = c.spec.component("synapse")
    depth = built.rings.shape[0]
    pre_act = c.source.states["act"]
    name = f"PropagateConnection({c.name})"
    reads = frozenset({f"{c.source.name}.act"}
                      | {f"{c.target.name}.{s}" for s in c.feedback.values()}
                      | {synapses(c.name, s) for s in c.states})
    writes = frozenset(synapses(c.name, s) for s in c.states)
    updates = frozenset({ring(c.target.name)})
    sources = (_connection_path(c),)
    what = ("learning", c)
    if c.n == 0:
        return Operation(name, "connections", lambda t: None, reads, writes, updates, sources,
                         what=what)
    rows = _ring_rows(built, c.kind * built.n_cells + c.target.cells.start, c.target.size)
    n = c.n
    x = np.zeros(n)
    out = np.zeros(n)
    y = {fb: np.zeros(n) for fb in c.feedback}
    update = syn.cls.make_step(syn.params, x, y, c.states, out)
    pre = c.pre
    post = c.post
    # y_s(t) = F_post(t - d_s): a ring of the bound post states, read per synapse at its delay
    max_d = int(c.delay.max())
    # each fills its own y[fb]: the order of the two kinds of reads does not matter
    now: list[tuple[np.ndarray, np.ndarray]] = []  # (post state, y): no delay
    past: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    for fb, state in c.feedback.items():
        src = c.target.states[state]
        if max_d == 0:
            now.append((src, y[fb]))
        else:
            hist = np.zeros((max_d + 1, c.target.size))
            c.history[fb] = hist  # reset and restored in place, so the flat view stays bound
            # flat index of (slot, post) for each residue of t, precomputed
            idx = np.stack([((r - c.delay) % (max_d + 1)) * c.target.size + post
                            for r in range(max_d + 1)])
            past.append((src, y[fb], hist, hist.reshape(-1), idx))
    all_sums = tuple((lag, _matvec_add(m)) for lag, m in output_sums(c))
    undelayed, delayed = tuple(now), tuple(past)
    depth_fb = max_d + 1

    def step(t: int) -> None:
        np.take(pre_act, pre, out=x)
        for src, dst in undelayed:
            np.take(src, post, out=dst)
        for src, dst, hist, flat, idx in delayed:
            r = t % depth_fb
            hist[r] = src
            np.take(flat, idx[r], out=dst)
        update()
        for lag, f in all_sums:
            f(out, rows[(t + lag) % depth])

    return Operation(name, "connections", step, reads, writes, updates, sources, what=what)
