"""Operations: each declares what it reads and writes and makes a closure for the hot loop.

The simulator calls ``step(t)`` of every operation of a phase in a fixed order; all look-ups
happen here, once, when the closure is made. The arrays are those of :mod:`neurosim.build`:
one pool of states in the global cell order, one input ring (R, 3, N) and ``modout``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .build import INPUT_STATES, Batch, Built, Connection, LinearBlock
from .errors import SimulationError

try:  # y += A @ x without allocating; scipy's own kernel behind csr_matrix @ vector
    from scipy.sparse._sparsetools import csr_matvec as _csr_matvec
except ImportError:  # pragma: no cover - very old or very new scipy
    _csr_matvec = None

TickStep = Callable[[int], None]


@dataclass
class Operation:
    """A named step with declared reads and writes (``"group.state"`` strings)."""

    name: str
    reads: set[str] = field(default_factory=set)
    writes: set[str] = field(default_factory=set)
    step: TickStep | None = None


def _matvec_add(m: sp.csr_matrix) -> Callable[[np.ndarray, np.ndarray], None]:
    """Return ``f(x, y)`` doing ``y += m @ x`` in place."""
    if _csr_matvec is not None:
        n_row, n_col = m.shape
        indptr, indices, data = m.indptr, m.indices, m.data

        def f(x, y):
            _csr_matvec(n_row, n_col, indptr, indices, data, x, y)
    else:  # pragma: no cover
        def f(x, y):
            y += m @ x
    return f


def _ring_rows(built: Built, row0: int, n_rows: int) -> tuple[np.ndarray, ...]:
    """Return the views ``ring[slot].ravel()[row0:row0 + n_rows]``, one per slot."""
    flat = built.rings.reshape(built.rings.shape[0], -1)  # a view: rings is C-contiguous
    return tuple(flat[s, row0:row0 + n_rows] for s in range(flat.shape[0]))


def _received(built: Built) -> np.ndarray:
    """Return the (3, N) mask of the input kinds any connection (or, for exc, module) feeds."""
    recv = np.zeros((3, built.n_cells), dtype=bool)
    for c in built.connections.values():
        if c.n:
            recv[c.kind, c.target.cells] = True
    for g in built.groups.values():
        if g.module_inputs:
            recv[0, g.cells] = True
    return recv


def _box(recv: np.ndarray, lo: int, hi: int) -> tuple[slice, slice] | None:
    """Return (kinds, cells) of the smallest box of ``recv[:, lo:hi]`` holding every True."""
    sub = recv[:, lo:hi]
    kinds, cells = np.flatnonzero(sub.any(axis=1)), np.flatnonzero(sub.any(axis=0))
    if not len(kinds):
        return None
    return (slice(int(kinds[0]), int(kinds[-1]) + 1),
            slice(lo + int(cells[0]), lo + int(cells[-1]) + 1))


def read_inputs(built: Built, due: Sequence[Batch]) -> Operation:
    """ReadInputs: the due groups take this tick's ring slot as their inputs; the slot is cleared.

    Parameters
    ----------
    built : Built
        The arrays.
    due : sequence of Batch
        The batches due at the ticks this operation runs at (one cycle position).

    Returns
    -------
    Operation
        Its step copies slot t mod R into ``exc_in``/``inh_in``/``mod_in`` of the due cells,
        clears the slot for *all* cells (inputs reaching a group that is not due are dropped)
        and adds the module outputs to ``exc_in``. A copy covers one contiguous run of due
        cells (batches of one schedule are adjacent), cut down to the box of kinds and cells
        that anything feeds: the rest of the ring is never written, and input kinds a group
        does not receive stay 0 (IQR), so a large group without inputs costs nothing.
    """
    rings, inputs, modout = built.rings, built.inputs, built.modout
    depth = rings.shape[0]
    exc = inputs[0]
    recv = _received(built)
    runs: list[list[int]] = []
    for b in sorted(due, key=lambda b: b.cells.start):
        if runs and runs[-1][1] == b.cells.start:
            runs[-1][1] = b.cells.stop
        else:
            runs.append([b.cells.start, b.cells.stop])
    boxes = [box for lo, hi in runs if (box := _box(recv, lo, hi)) is not None]
    copies = tuple((inputs[k, c], tuple(rings[s, k, c] for s in range(depth))) for k, c in boxes)
    whole = _box(recv, 0, built.n_cells)
    clears = tuple(() if whole is None else (rings[(s, *whole)],) for s in range(depth))
    groups = [g for b in due for g in b.groups]
    fed = [g for g in groups if g.module_inputs]
    adds = []
    for lo, hi in runs:
        inside = [g for g in fed if lo <= g.cells.start < hi]
        if inside:
            # One add over the span of the fed groups; the cells between them add modout's
            # +0.0, which leaves every ring value unchanged (a ring slot, cleared to +0.0 and
            # summed into, never holds -0.0).
            a, z = min(g.cells.start for g in inside), max(g.cells.stop for g in inside)
            adds.append((exc[a:z], modout[a:z]))
    for g in fed:  # a second module port into the same group: IQR sums all module outputs
        adds.extend((exc[g.cells], m) for m in g.module_inputs[1:])
    adds = tuple(adds)

    if depth == 1:
        pairs = tuple((dst, src[0]) for dst, src in copies)
        clear = clears[0]

        def step(t):
            for dst, src in pairs:
                np.copyto(dst, src)
            for slot in clear:
                slot.fill(0.0)
            for dst, m in adds:
                np.add(dst, m, out=dst)
    else:
        def step(t):
            k = t % depth
            for dst, src in copies:
                np.copyto(dst, src[k])
            for slot in clears[k]:
                slot.fill(0.0)
            for dst, m in adds:
                np.add(dst, m, out=dst)

    n = len(groups)
    name = f"ReadInputs({n} group{'s' * (n != 1)})" if n else "ClearInputs"
    return Operation(name, {"rings", "modules.outputs"},
                     {"rings"} | {f"{g.name}.{s}" for g in groups for s in INPUT_STATES}, step)


def integrate_batch(b: Batch) -> Operation:
    """IntegrateGroup(s): the neuron type's update over all cells of a batch in one call.

    The inputs were summed by :func:`read_inputs` (IQR §2.0). A batch of several groups has
    identical scalar parameters and draws no random numbers, so one ``make_step`` over the
    concatenated cells computes exactly what one call per group would.
    """
    neuron = b.neuron
    update = neuron.cls.make_step(neuron.params, b.states, b.rng)
    names = [g.name for g in b.groups]
    if len(names) == 1:
        name = f"IntegrateGroup({names[0]})"
        label = names[0]

        def step(t):
            try:  # costs nothing until something raises
                update()
            except SimulationError as exc:
                raise SimulationError(f"group '{label}': {exc}") from None
    else:
        name = f"IntegrateGroups({neuron.type}: {', '.join(names)})"

        def step(t):
            try:
                update()
            except SimulationError as exc:
                _raise_in_member(b, exc)

    reads = {f"{g}.inputs" for g in names}
    writes = {f"{g.name}.{s}" for g in b.groups for s in g.states}
    return Operation(name, reads, writes, step)


def _raise_in_member(b: Batch, exc: SimulationError) -> None:
    """Re-run a failed batch update group by group, so the error names the group and its cell.

    The built-in types check before they write (a failing tick leaves the states as they
    were), so the group that raises again is the one whose cells caused the error.
    """
    for g in b.groups:
        single = b.neuron.cls.make_step(b.neuron.params, g.states, g.rng)
        try:
            single()
        except SimulationError as inner:
            raise SimulationError(f"group '{g.name}': {inner}") from None
    names = ", ".join(g.name for g in b.groups)
    raise SimulationError(f"groups {names}: {exc}") from None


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

        def step(t):
            f(x, y)
    else:
        terms = tuple(terms)

        def step(t):
            for lag, f, x, ys in terms:
                f(x, ys[(t + lag) % depth])

    conns = [built.connections[n] for n in block.connections]
    if block.fused:
        (term,) = block.terms
        n = len(conns)
        name = f"PropagateLinear(delay {term.delay}: {n} connection{'s' * (n != 1)})"
    else:
        name = f"PropagateConnection({conns[0].name})"
    return Operation(name, {f"{c.source.name}.act" for c in conns},
                     {f"{c.target.name}.inputs" for c in conns}, step)


def propagate_connection(built: Built, c: Connection) -> Operation:
    """PropagateConnection: a learning (non-linear) synapse's outputs into the target's ring."""
    syn = c.spec.component("synapse")
    depth = built.rings.shape[0]
    pre_act = c.source.states["act"]
    reads = {f"{c.source.name}.act"} | {f"{c.target.name}.{s}" for s in c.feedback.values()}
    op = Operation(f"PropagateConnection({c.name})", reads,
                   {f"{c.target.name}.inputs", f"{c.name}.state"})
    if c.n == 0:
        op.step = lambda t: None
        return op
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
    fb_reads = []
    for fb, state in c.feedback.items():
        src = c.target.states[state]
        if max_d == 0:
            fb_reads.append((src, y[fb], post, None, None))
        else:
            hist = np.zeros((max_d + 1, c.target.size))
            c.history[fb] = hist  # reset and restored in place, so the flat view stays bound
            # flat index of (slot, post) for each residue of t, precomputed
            idx = np.stack([((r - c.delay) % (max_d + 1)) * c.target.size + post
                            for r in range(max_d + 1)])
            fb_reads.append((src, y[fb], None, (hist, hist.reshape(-1)), idx))
    sums = []
    for d in np.unique(c.delay):
        sel = c.delay == d
        m = sp.csr_matrix((c.gain[sel], (post[sel], np.flatnonzero(sel))),
                          shape=(c.target.size, n))
        sums.append((1 + int(d), _matvec_add(m)))
    sums = tuple(sums)
    fb_reads = tuple(fb_reads)

    def step(t):
        np.take(pre_act, pre, out=x)
        for src, dst, idx0, ring, idx in fb_reads:
            if ring is None:
                np.take(src, idx0, out=dst)
            else:
                hist, flat = ring
                r = t % len(idx)
                hist[r] = src
                np.take(flat, idx[r], out=dst)
        update()
        for lag, f in sums:
            f(out, rows[(t + lag) % depth])

    op.step = step
    return op


def apply_stimulus(built: Built, i: int) -> Operation:
    """ApplyStimulus: IQR state manipulation of ``act`` right after the group update."""
    s = built.spec.stimuli[i]
    act = built.groups[s.group].states["act"]
    values = np.broadcast_to(np.asarray(s.values, dtype=np.float64).ravel(), act.shape).copy()
    first, last, every = s.from_tick, s.to_tick, s.every
    mode = s.mode

    def active(t):
        return t >= first and (last is None or t <= last) and (t - first) % every == 0

    if mode == "clamp":
        def step(t):
            if active(t):
                act[:] = values
    elif mode == "add":
        def step(t):
            if active(t):
                np.add(act, values, out=act)
    else:
        def step(t):
            if active(t):
                np.multiply(act, values, out=act)
    return Operation(f"ApplyStimulus({s.group}, {mode})", {f"{s.group}.act"},
                     {f"{s.group}.act"}, step)
