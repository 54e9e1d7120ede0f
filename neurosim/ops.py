"""Operations: each declares what it reads and writes and makes a closure for the hot loop.

The simulator calls ``step(t)`` of every operation of a phase in a fixed order; all look-ups
happen here, once, when the closure is made.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .build import Built, Connection, Group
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


def integrate_group(g: Group) -> Operation:
    """IntegrateGroup: sum inputs (IQR §2.0), then the neuron type's update."""
    s = g.states
    neuron = g.spec.neuron_type
    update = neuron.cls.make_step(neuron.params, s, g.rng)
    exc, inh, mod = s["exc_in"], s["inh_in"], s["mod_in"]
    extra = tuple(g.module_inputs)
    rings = g.rings
    depth = rings.shape[1] if rings is not None else 0
    update = _naming_errors(update, g.name)

    if rings is None:
        def step(t):
            if extra:
                exc.fill(0.0)
                for m in extra:
                    np.add(exc, m, out=exc)
            update()
    else:
        # only the input kinds some connection delivers are copied: the others stay 0
        pairs = tuple((rings[k], (exc, inh, mod)[k]) for k in g.input_kinds)
        clear_exc = bool(extra) and 0 not in g.input_kinds

        def step(t):
            k = t % depth
            for ring, dst in pairs:
                row = ring[k]
                dst[:] = row
                row.fill(0.0)
            if clear_exc:
                exc.fill(0.0)
            for m in extra:
                np.add(exc, m, out=exc)
            update()

    name = g.name
    return Operation(f"IntegrateGroup({name})", {f"{name}.inputs"},
                     {f"{name}.{st}" for st in s}, step)


def _naming_errors(update, name: str):
    """Wrap a neuron step so that its SimulationErrors name the group (try costs nothing)."""

    def step():
        try:
            update()
        except SimulationError as exc:
            raise SimulationError(f"group '{name}': {exc}") from None

    return step


def propagate_connection(c: Connection) -> Operation:
    """PropagateConnection: synapse outputs of this tick into the target's input ring."""
    syn = c.spec.component("synapse")
    ring = c.target.rings[c.kind]
    depth = ring.shape[0]
    pre_act = c.source.states["act"]
    reads = {f"{c.source.name}.act"} | {f"{c.target.name}.{s}" for s in c.feedback.values()}
    op = Operation(f"PropagateConnection({c.name})", reads,
                   {f"{c.target.name}.inputs", f"{c.name}.state"})
    delays = np.unique(c.delay)
    if c.n == 0:
        op.step = lambda t: None
        return op
    if syn.cls.linear:
        w = c.states.get("weight", c.weight0) * c.gain
        mats = []
        for d in delays:
            sel = c.delay == d
            m = sp.csr_matrix((w[sel], (c.post[sel], c.pre[sel])),
                              shape=(c.target.size, c.source.size))
            m.sum_duplicates()
            mats.append(((1 + int(d)), _matvec_add(m)))
        if len(mats) == 1 and depth == 1:
            f = mats[0][1]
            row = ring[0]
            op.step = lambda t: f(pre_act, row)
        else:
            mats = tuple(mats)

            def step(t):
                for lag, f in mats:
                    f(pre_act, ring[(t + lag) % depth])
            op.step = step
        return op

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
            c.history[fb] = hist
            # flat index of (slot, post) for each residue of t, precomputed
            idx = np.stack([((r - c.delay) % (max_d + 1)) * c.target.size + post
                            for r in range(max_d + 1)])
            fb_reads.append((src, y[fb], None, hist, idx))
    sums = []
    for d in delays:
        sel = c.delay == d
        m = sp.csr_matrix((c.gain[sel], (post[sel], np.flatnonzero(sel))),
                          shape=(c.target.size, n))
        sums.append((1 + int(d), _matvec_add(m)))
    sums = tuple(sums)
    fb_reads = tuple(fb_reads)

    def step(t):
        np.take(pre_act, pre, out=x)
        for src, dst, idx0, hist, idx in fb_reads:
            if hist is None:
                np.take(src, idx0, out=dst)
            else:
                r = t % hist.shape[0]
                hist[r] = src
                np.take(hist.ravel(), idx[r], out=dst)
        update()
        for lag, f in sums:
            f(out, ring[(t + lag) % depth])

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
