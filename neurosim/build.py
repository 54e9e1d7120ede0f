"""Build: turn a validated spec into flat arrays and operations (the simulator sees only these).

Layout of the arrays
--------------------
* Groups are partitioned into **batches**: groups of one neuron type with identical parameters,
  the same process schedule (``every``, ``offset``) and no random draws are updated by one
  ``make_step`` call over the concatenation of their cells (``build(fuse=False)`` gives every
  group its own batch). A group that draws random numbers stays alone, so its stream (keyed by
  its name) is unchanged.
* Every group cell has one index in the **global cell order**: by schedule, then batch (by its
  first group's name), then group (by name). ``Group.cells`` is the group's slice of it.
* All states live in one contiguous float64 ``pool``, laid out by state, then batch, then
  group: ``pool[0:3N]`` is ``inputs`` (exc_in, inh_in, mod_in of all N cells, in cell order),
  ``pool[3N:4N]`` is ``act``, then one section per further state (``vm``, ...) holding the
  batches that have it. Every state of a batch is one contiguous view and every group state a
  subslice of it, so a single reduction guards against NaN and a checkpoint is one copy.
* One input ring ``rings`` of shape (R, 3, N), R = 1 + the largest delay of any synapse: a
  connection run at tick t with delay d adds into slot (t + 1 + d) mod R, and at tick t the
  due groups copy slot t mod R into their inputs before the slot is cleared for everyone. That
  is IQR's one-tick latency plus the per-synapse delay (iqr.md §3.1, §3.7); inputs arriving at
  a tick where their group is not due are dropped.
* Module output ports are views of ``modout`` (N,) at their target group's cells (a second
  port feeding the same group gets its own array), added to ``exc_in`` with the ring.
* Linear synapses (``fixed``) become sparse matrices with the attenuation gain folded in: with
  fusion one CSR matrix per distinct delay over *all* linear connections (rows: the flat ring
  slot, kind-major; columns: ``act``), otherwise one per connection and delay. Learning
  synapses keep per-synapse states and sum through a CSR matrix per delay over the synapse
  outputs into the same rings. Every ring row receives its terms in connection-name order,
  fused or not, so fusion changes no bit of the result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import scipy.sparse as sp

from .errors import BuildError, ConfigError
from .modules import Module, ModuleContext
from .seeding import stream
from .spec.load import load_weights
from .spec.schema import Component, ConnectionSpec, GroupSpec, SystemSpec
from .types.connectivity import expand
from .types.functions import delays as delay_values
from .types.functions import gains as gain_values
from .types.registry import did_you_mean
from .types.topology import Topology

KIND_INDEX = {"excitatory": 0, "inhibitory": 1, "modulatory": 2}
INPUT_STATES = ("exc_in", "inh_in", "mod_in")


@dataclass
class Group:
    """A built group: its states (views into the pool) and its place in the cell order."""

    name: str
    process: str
    spec: GroupSpec
    topology: Topology
    states: dict[str, np.ndarray] = field(default_factory=dict)
    # its cells in the global order (of inputs, act, rings and modout)
    cells: slice = field(default_factory=lambda: slice(0, 0))
    module_inputs: list[np.ndarray] = field(default_factory=list)  # [0] is a view of modout
    rng: np.random.Generator | None = None

    @property
    def size(self) -> int:
        """Number of cells."""
        return self.topology.size


@dataclass
class Batch:
    """Groups updated by one ``make_step`` call over the concatenation of their cells."""

    groups: tuple[Group, ...]
    neuron: Component
    every: int
    offset: int
    cells: slice = field(default_factory=lambda: slice(0, 0))
    states: dict[str, np.ndarray] = field(default_factory=dict)  # views over all its cells

    @property
    def rng(self) -> np.random.Generator:
        """The stream passed to ``make_step``: the group's own (batches of several never draw)."""
        return self.groups[0].rng

    @property
    def size(self) -> int:
        """Number of cells."""
        return self.cells.stop - self.cells.start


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


@dataclass
class BoundModule:
    """A module instance with its port arrays bound to groups."""

    process: str
    module: Module
    ctx: ModuleContext
    inputs: dict[str, np.ndarray]
    outputs: dict[str, np.ndarray]
    every: int
    offset: int


@dataclass
class Built:
    """Everything the simulator needs: arrays, modules and the spec they came from."""

    spec: SystemSpec
    groups: dict[str, Group]
    connections: dict[str, Connection]
    modules: dict[str, BoundModule]
    pool: np.ndarray
    seed: int
    batches: list[Batch] = field(default_factory=list)
    rings: np.ndarray = field(default_factory=lambda: np.zeros((1, 3, 0)))  # (R, 3, N)
    modout: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (N,)
    propagation: list[LinearBlock | Connection] = field(default_factory=list)  # in run order
    fuse: bool = True
    layout: tuple = ()  # (group, state, start, stop) of every view: checks checkpoints

    @property
    def n_cells(self) -> int:
        """Number of cells of all groups, N."""
        return self.modout.shape[0]

    @property
    def inputs(self) -> np.ndarray:
        """(3, N) view of the pool: exc_in, inh_in, mod_in of every cell."""
        n = self.n_cells
        return self.pool[:3 * n].reshape(3, n)

    @property
    def act(self) -> np.ndarray:
        """(N,) view of the pool: ``act`` of every cell."""
        n = self.n_cells
        return self.pool[3 * n:4 * n]

    @property
    def dt(self) -> float:
        """Seconds per tick."""
        return self.spec.dt


def topology_of(g: GroupSpec) -> Topology:
    """Return the lattice of a group spec."""
    t = g.topology
    if t is not None and t.type == "sparse":
        return Topology.sparse(np.asarray(t.points or [], dtype=np.int64).reshape(-1, 2))
    w, h = g.width_height
    return Topology.rect(w, h, t.wrap_x if t else False, t.wrap_y if t else False)


def build(spec: SystemSpec, seed: int | None = None, fuse: bool = True) -> Built:
    """Build a spec into arrays.

    Parameters
    ----------
    spec : SystemSpec
        A validated system (from :func:`neurosim.load`).
    seed : int, optional
        Overrides ``spec.seed``.
    fuse : bool, default True
        Batch groups of identical type, parameters and schedule into one update each, and
        propagate all linear connections of one delay with one sparse product. ``False``
        updates every group and propagates every connection on its own (the reference the
        fused build is tested against; the results are bit-identical).

    Raises
    ------
    BuildError
        With the YAML location of the part that cannot be built.
    """
    seed = spec.seed if seed is None else seed
    groups = _build_groups(spec, seed)
    batches = _batch_groups(spec, groups, fuse)
    pool, layout, n_cells = _allocate_pool(batches)
    connections = {}
    for c in sorted(spec.connections, key=lambda c: c.name):
        connections[c.name] = _build_connection(spec, c, groups, seed)
    depth = max([int(c.delay.max()) + 1 for c in connections.values() if c.n] + [1])
    built = Built(spec, groups, connections, {}, pool, seed, batches=batches,
                  rings=np.zeros((depth, 3, n_cells)), modout=np.zeros(n_cells), fuse=fuse,
                  layout=layout)
    built.modules = _build_modules(spec, groups, built.modout, seed)
    built.propagation = _propagation(built, fuse)
    return built


def _build_groups(spec: SystemSpec, seed: int) -> dict[str, Group]:
    groups = {}
    for pname, proc in spec.processes.items():
        if proc.offset >= proc.every:
            raise BuildError("offset must be smaller than every",
                             *spec.at(("processes", pname, "offset")))
        for gname, g in proc.groups.items():
            try:
                topo = topology_of(g)
            except BuildError as exc:
                raise BuildError(exc.message, *spec.at(g._path + ("topology",))) from None
            if topo.size < 1:
                raise BuildError("a group needs at least one cell", *spec.at(g._path))
            if "act" not in g.neuron_type.cls.all_states():
                raise BuildError(f"neuron type '{g.neuron_type.type}' has no state 'act'",
                                 *spec.at(g._path))
            groups[gname] = Group(gname, pname, g, topo, rng=stream(seed, "group", gname))
    return dict(sorted(groups.items()))


def batchable(neuron: Component) -> bool:
    """Whether groups of this neuron type and parameters may share one update.

    The type must draw no random numbers (else each group keeps its own stream) and update
    every cell on its own; a plugin type whose step couples cells (a normalisation over the
    group, say) opts out with the class attribute ``elementwise = False``.
    """
    cls, p = neuron.cls, neuron.params
    if not getattr(cls, "elementwise", True):
        return False
    # probability 1 or 0 is how the built-in types say "no draw" (iqr.md §2): see _make_mask
    return not cls.uses_rng or getattr(p, "probability", None) in (0.0, 1.0)


def _params_key(neuron: Component) -> tuple:
    # repr keeps 0.0 and -0.0 apart: merging them could change the sign of a zero somewhere
    return (neuron.cls, tuple((k, repr(v)) for k, v in sorted(neuron.params.model_dump().items())))


def _batch_groups(spec: SystemSpec, groups: dict[str, Group], fuse: bool) -> list[Batch]:
    keyed: dict[tuple, list[Group]] = {}
    for g in groups.values():  # by name: a batch lists its groups in name order
        proc = spec.processes[g.process]
        neuron = g.spec.neuron_type
        kind = _params_key(neuron) if fuse and batchable(neuron) else ("group", g.name)
        keyed.setdefault((proc.every, proc.offset, kind), []).append(g)
    batches = [Batch(tuple(gs), gs[0].spec.neuron_type, every, offset)
               for (every, offset, _), gs in keyed.items()]
    # schedule first, so that groups due together are contiguous and read their inputs in one
    # copy; then by the first group's name: never by the order the groups were written in
    batches.sort(key=lambda b: (b.every, b.offset, b.groups[0].name))
    return batches


def _allocate_pool(batches: list[Batch]) -> tuple[np.ndarray, tuple, int]:
    i = 0
    for b in batches:
        b.cells = slice(i, i + sum(g.size for g in b.groups))
        for g in b.groups:
            g.cells = slice(i, i + g.size)
            i += g.size
    n_cells = i
    order = list(INPUT_STATES) + ["act"]
    for b in batches:
        order += [s for s in b.neuron.cls.all_states() if s not in order]
    sections = [(s, [b for b in batches if s in b.neuron.cls.all_states()]) for s in order]
    pool = np.zeros(sum(b.size for _, bs in sections for b in bs), dtype=np.float64)
    layout = []
    i = 0
    for s, bs in sections:
        for b in bs:
            b.states[s] = pool[i:i + b.size]
            for g in b.groups:
                lo = i + g.cells.start - b.cells.start
                layout.append((g.name, s, lo, lo + g.size))
            i += b.size
    for b in batches:  # each group's states in its type's order (recording, NaN guard)
        for g in b.groups:
            rel = slice(g.cells.start - b.cells.start, g.cells.stop - b.cells.start)
            g.states = {s: b.states[s][rel] for s in b.neuron.cls.all_states()}
    return pool, tuple(sorted(layout)), n_cells


def _build_connection(spec: SystemSpec, c: ConnectionSpec, groups: dict[str, Group],
                      seed: int) -> Connection:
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


def _explicit_weights(spec: SystemSpec, c: ConnectionSpec, syn, n_pre: int, n_post: int):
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


def _build_modules(spec: SystemSpec, groups: dict[str, Group], modout: np.ndarray,
                   seed: int) -> dict:
    out = {}
    for pname, proc in sorted(spec.processes.items()):
        m = proc.module
        if m is None:
            continue
        comp = m._module
        ctx = ModuleContext(name=pname, dt=spec.dt, rng=stream(seed, "module", pname),
                            seed=seed)
        base = ("processes", pname, "module")
        try:
            module = comp.cls(comp.params, ctx)
        except ConfigError as exc:
            raise ConfigError(exc.message, exc.location or spec.where(base + ("params",)),
                              exc.key or ".".join(base + ("params",))) from None
        inputs, outputs = {}, {}
        for side, ports, arrays in (("inputs", module.inputs, inputs),
                                    ("outputs", module.outputs, outputs)):
            binding = getattr(m, side)
            for port, gname in binding.items():
                path = base + (side, port)
                if port not in ports:
                    raise BuildError(
                        f"module '{comp.type}' has no {side[:-1]} port '{port}'"
                        f"{did_you_mean(port, ports)}; ports: {', '.join(ports) or 'none'}",
                        *spec.at(path, key=True))
                g = groups[gname]
                if ports[port].size != g.size:
                    raise BuildError(
                        f"port '{port}' of module '{comp.type}' has {ports[port].size} cells but "
                        f"group '{gname}' has {g.size}", *spec.at(path))
            for port, p in ports.items():
                if port not in binding:
                    arrays[port] = np.zeros(p.size)
                elif side == "inputs":
                    arrays[port] = groups[binding[port]].states["act"]
                else:
                    g = groups[binding[port]]
                    # the first port feeding a group writes straight into modout, so the
                    # group reads all its module input with the ring in one add per tick
                    arrays[port] = modout[g.cells] if not g.module_inputs else np.zeros(p.size)
                    g.module_inputs.append(arrays[port])
        out[pname] = BoundModule(pname, module, ctx, inputs, outputs, proc.every, proc.offset)
    peers = MappingProxyType({name: bm.module for name, bm in out.items()})
    for bm in out.values():
        bm.ctx.peers = peers
    return out


def _connection_matrix(c: Connection, d: int) -> sp.csr_matrix:
    """Return the (target × source) matrix of the synapses of ``c`` of delay ``d`` (with gains)."""
    w = c.states.get("weight", c.weight0) * c.gain
    sel = c.delay == d
    m = sp.csr_matrix((w[sel], (c.post[sel], c.pre[sel])), shape=(c.target.size, c.source.size))
    m.sum_duplicates()
    return m


def _propagation(built: Built, fuse: bool) -> list[LinearBlock | Connection]:
    """Return the connection phase in order: linear blocks and learning connections.

    Unfused, every connection is its own operation, in name order. Fused, the linear
    connections are merged into one product per delay, and a ring row must still receive its
    terms in connection-name order: a linear connection that sorts after p learning
    connections into the same (target, kind) goes to phase p, which runs after the p-th of
    those learning connections. Most systems have one phase; the order of the sums, and so
    every bit of the result, is the same as unfused.
    """
    n = built.n_cells
    conns = list(built.connections.values())  # by name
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
        rows, cols, vals, names = [], [], [], []
        for c in conns:
            if not (c.delay == d).any():
                continue
            m = _connection_matrix(c, int(d))
            r = np.repeat(np.arange(m.shape[0]), np.diff(m.indptr))
            rows.append(r + c.kind * n + c.target.cells.start)
            cols.append(m.indices + c.source.cells.start)
            vals.append(m.data)
            names.append(c.name)
        rows, cols, vals = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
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


def schedule_cycle(built: Built) -> int:
    """Length of one cycle of the per-tick schedule: the lcm of the processes' ``every``."""
    cycle = 1
    for p in built.spec.processes.values():
        cycle = math.lcm(cycle, p.every)
    return cycle


def export_connectivity(built: Built) -> dict[str, dict[str, Any]]:
    """Return the expanded connectivity of every connection (pre, post, distance, delay, gain)."""
    return {name: {"pre": c.pre, "post": c.post, "dist": c.dist, "delay": c.delay,
                   "gain": c.gain, "weight": c.weight0}
            for name, c in built.connections.items()}
