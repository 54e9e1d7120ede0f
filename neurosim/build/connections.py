"""Connections: expanded synapses; the linear ones compiled into CSR matrices (docs/design.md §2).

* One input ring ``rings`` of shape (R, 3, N), R = 1 + the largest delay of any synapse: a
  connection run at tick t with delay d adds into slot (t + 1 + d) mod R, and at tick t the
  due groups copy slot t mod R into their inputs before the slot is cleared for everyone. That
  is IQR's one-tick latency plus the per-synapse delay (docs/design.md §3); inputs arriving at
  a tick where their group is not due are dropped.
* Linear synapses (``fixed``) become sparse matrices with the attenuation gain folded in: with
  fusion one CSR matrix per distinct delay over *all* linear connections (rows: the flat ring
  slot, kind-major; columns: ``act``), otherwise one per connection and delay. Learning
  synapses keep per-synapse states and sum through a CSR matrix per delay over the synapse
  outputs into the same rings. Every ring row receives its terms in connection-name order,
  fused or not, so fusion changes no bit of the result.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.sparse as sp

from ..errors import BuildError, ConfigError
from ..seeding import stream
from ..spec.load import load_weights
from ..spec.schema import ConnectionSpec, SystemSpec
from ..types.connectivity import expand
from ..types.functions import delays as delay_values
from ..types.functions import gains as gain_values
from .layout import Group

if TYPE_CHECKING:
    from . import Built

KIND_INDEX = {"excitatory": 0, "inhibitory": 1, "modulatory": 2}


@dataclass
class Connection:
    """A built connection: expanded synapses, their delays, gains and states."""

    name: str
    spec: ConnectionSpec
    source: Group
    target: Group
    pre: np.ndarray
    post: np.ndarray
    dist: np.ndarray
    delay: np.ndarray
    gain: np.ndarray
    weight0: np.ndarray  # initial per-synapse weight (restored on an episode reset)
    states: dict[str, np.ndarray] = field(default_factory=dict)
    feedback: dict[str, str] = field(default_factory=dict)  # feedback input -> target state
    history: dict[str, np.ndarray] = field(default_factory=dict)  # delayed feedback rings

    @property
    def n(self) -> int:
        """Number of synapses."""
        return len(self.pre)

    @property
    def kind(self) -> int:
        """0, 1, 2 for excitatory, inhibitory, modulatory."""
        return KIND_INDEX[self.spec.kind]

    @property
    def linear(self) -> bool:
        """Whether the synapse type is linear (compiled into :class:`LinearTerm` matrices)."""
        return bool(self.spec.component("synapse").cls.linear)


@dataclass
class LinearTerm:
    """``ring_slot[row0:row0 + R] += matrix @ act[col0:col0 + C]``, for synapses of one delay.

    ``ring_slot`` is a slot of :attr:`Built.rings` flattened to (3N,): row k·N + i is cell i's
    input of kind k.
    """

    delay: int
    matrix: sp.csr_matrix
    row0: int
    col0: int


@dataclass
class LinearBlock:
    """Linear connections propagated together: one term per delay."""

    connections: tuple[str, ...]
    terms: list[LinearTerm]
    fused: bool  # True: all linear connections of one delay; False: one connection



def build_connection(spec: SystemSpec, c: ConnectionSpec, groups: dict[str, Group],
                     seed: int) -> Connection:
    """Expand one connection's synapses (pattern × arborization, delays, gains, weights)."""
    src, tgt = groups[c.source], groups[c.target]
    rng = stream(seed, "connection", c.name)
    pat, arb = c.component("pattern"), c.component("arborization")
    try:
        syn = expand(pat.cls, pat.params, arb.cls, arb.params, src.topology, tgt.topology, rng)
    except BuildError as exc:
        raise BuildError(f"connection '{c.name}': {exc.message}",
                         *spec.at(c._path + ("pattern",))) from None
    fields = {}
    for f, fn in (("delay", delay_values), ("attenuation", gain_values)):
        comp = c.component(f)
        try:
            fields[f] = fn(comp.cls, comp.params, syn.dist, rng)
        except BuildError as exc:
            raise BuildError(f"connection '{c.name}': {exc.message}",
                             *spec.at(c._path + (f,))) from None
    synapse = c.component("synapse")
    n = len(syn.pre)
    if c.weights is not None:
        weight0 = _explicit_weights(spec, c, syn, src.size, tgt.size)
    else:
        weight0 = np.full(n, float(synapse.cls.initial_weight(synapse.params)))
    conn = Connection(c.name, c, src, tgt, syn.pre.astype(np.int64), syn.post.astype(np.int64),
                      syn.dist.astype(np.float64), fields["delay"].astype(np.int64),
                      fields["attenuation"].astype(np.float64), weight0)
    for s in synapse.cls.states:
        conn.states[s] = weight0.copy() if s == "weight" else np.zeros(n)
    conn.feedback = {**synapse.cls.feedback, **c.feedback}
    return conn


def _explicit_weights(spec: SystemSpec, c: ConnectionSpec, syn: Any, n_pre: int,
                      n_post: int) -> np.ndarray:
    where, key = spec.at(c._path + ("weights",))
    base = Path(spec.where(c._path).file).parent
    w = load_weights(c.weights, where, key, base)
    n = len(syn.pre)
    if w.ndim == 0:
        return np.full(n, float(w))
    if w.shape == (n_post, n_pre):
        return w[syn.post, syn.pre].astype(np.float64)
    if w.ndim == 1 and w.shape[0] == n:
        return w.astype(np.float64)
    raise ConfigError(
        f"weights have shape {list(w.shape)}; expected [{n_post}, {n_pre}] (post × pre: "
        f"'{c.target}' has {n_post} cells, '{c.source}' has {n_pre}) or [{n}] (one per synapse)",
        where, key)



def _connection_matrix(c: Connection, d: int) -> sp.csr_matrix:
    """Return the (target × source) matrix of the synapses of ``c`` of delay ``d`` (with gains)."""
    w = c.states.get("weight", c.weight0) * c.gain
    sel = c.delay == d
    m = sp.csr_matrix((w[sel], (c.post[sel], c.pre[sel])), shape=(c.target.size, c.source.size))
    m.sum_duplicates()
    return m


def propagation(conns: list[Connection], n: int, fuse: bool) -> list[LinearBlock | Connection]:
    """Return the connection phase in order: linear blocks and learning connections.

    ``conns`` are all connections, by name; ``n`` is the number of cells. Unfused, every
    connection is its own operation, in name order. Fused, the linear connections are merged
    into one product per delay, and a ring row must still receive its terms in
    connection-name order: a linear connection that sorts after p learning connections into
    the same (target, kind) goes to phase p, which runs after the p-th of those learning
    connections. Most systems have one phase; the order of the sums, and so every bit of the
    result, is the same as unfused.
    """
    if not fuse:
        unfused: list[LinearBlock | Connection] = []
        for c in conns:
            if not c.linear:
                unfused.append(c)
            elif c.n:
                terms = [LinearTerm(int(d), _connection_matrix(c, int(d)),
                                    c.kind * n + c.target.cells.start, c.source.cells.start)
                         for d in np.unique(c.delay)]
                unfused.append(LinearBlock((c.name,), terms, False))
        return unfused
    seen: dict[tuple[str, int], int] = {}  # learning connections so far, per (target, kind)
    rank: dict[str, int] = {}
    for c in conns:
        key = (c.target.name, c.kind)
        rank[c.name] = seen.get(key, 0)
        if not c.linear and c.n:
            seen[key] = rank[c.name] + 1
    order: list[LinearBlock | Connection] = []
    for p in range(max(rank.values(), default=0) + 1):
        order += _fused_blocks(n, [c for c in conns if c.linear and c.n and rank[c.name] == p])
        order += [c for c in conns if not c.linear and rank[c.name] == p]
    return order


def _fused_blocks(n: int, conns: list[Connection]) -> list[LinearBlock]:
    """Return one block per delay over the linear connections ``conns`` (in name order)."""
    blocks = []
    for d in np.unique(np.concatenate([c.delay for c in conns])) if conns else ():
        row_parts: list[np.ndarray] = []
        col_parts: list[np.ndarray] = []
        val_parts: list[np.ndarray] = []
        names: list[str] = []
        for c in conns:
            if not (c.delay == d).any():
                continue
            m = _connection_matrix(c, int(d))
            r = np.repeat(np.arange(m.shape[0]), np.diff(m.indptr))
            row_parts.append(r + c.kind * n + c.target.cells.start)
            col_parts.append(m.indices + c.source.cells.start)
            val_parts.append(m.data)
            names.append(c.name)
        rows, cols = np.concatenate(row_parts), np.concatenate(col_parts)
        vals = np.concatenate(val_parts)
        # A stable sort by row keeps, within a row, the connections in name order and each
        # connection's entries in its own CSR order; duplicates across connections are kept.
        # csr_matvec then adds exactly the terms the per-connection products would have added,
        # in the same order, so the fused sum is bit-identical to the unfused one.
        order = np.argsort(rows, kind="stable")
        row0, col0 = int(rows.min()), int(cols.min())
        n_rows, n_cols = int(rows.max()) + 1 - row0, int(cols.max()) + 1 - col0
        indptr = np.concatenate([[0], np.cumsum(np.bincount(rows - row0, minlength=n_rows))])
        m = sp.csr_matrix((vals[order], cols[order] - col0, indptr), shape=(n_rows, n_cols))
        blocks.append(LinearBlock(tuple(names), [LinearTerm(int(d), m, row0, col0)], True))
    return blocks


def export_connectivity(built: Built) -> dict[str, dict[str, Any]]:
    """Return the expanded connectivity of every connection (pre, post, distance, delay, gain)."""
    return {name: {"pre": c.pre, "post": c.post, "dist": c.dist, "delay": c.delay,
                   "gain": c.gain, "weight": c.weight0}
            for name, c in built.connections.items()}
