"""Build: turn a validated spec into flat arrays and operations (the simulator sees only these).

Layout of the arrays
--------------------
* every state of every group lives in one contiguous float64 ``pool`` (a view per state), so a
  single reduction guards against NaN and a checkpoint is one copy;
* every group that receives connections owns three input rings (excitatory, inhibitory,
  modulatory) of shape (R, N), R = 1 + its largest incoming delay: a connection run at tick t
  with delay d adds into slot (t + 1 + d) mod R, and the group reads (then clears) slot t mod R
  at tick t. That is IQR's one-tick latency plus the per-synapse delay (iqr.md §3.1, §3.7);
* linear synapses (``fixed``) become one CSR matrix per distinct delay with the attenuation
  gain folded in; learning synapses keep per-synapse states and sum through a CSR matrix per
  delay over the synapse outputs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

from .errors import BuildError, ConfigError
from .modules import Module, ModuleContext
from .seeding import stream
from .spec.load import load_weights
from .spec.schema import ConnectionSpec, GroupSpec, SystemSpec
from .types.connectivity import expand
from .types.functions import delays as delay_values
from .types.functions import gains as gain_values
from .types.registry import did_you_mean
from .types.topology import Topology

KIND_INDEX = {"excitatory": 0, "inhibitory": 1, "modulatory": 2}


@dataclass
class Group:
    """A built group: its states (views into the pool) and input rings."""

    name: str
    process: str
    spec: GroupSpec
    topology: Topology
    states: dict[str, np.ndarray] = field(default_factory=dict)
    rings: np.ndarray | None = None  # (3, R, N): excitatory, inhibitory, modulatory
    input_kinds: tuple[int, ...] = ()  # which of the three rings any connection feeds
    module_inputs: list[np.ndarray] = field(default_factory=list)
    rng: np.random.Generator | None = None

    @property
    def size(self) -> int:
        """Number of cells."""
        return self.topology.size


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

    @property
    def dt(self) -> float:
        """Seconds per tick."""
        return self.spec.dt


def topology_of(g: GroupSpec) -> Topology:
    """The lattice of a group spec."""
    t = g.topology
    if t is not None and t.type == "sparse":
        return Topology.sparse(np.asarray(t.points or [], dtype=np.int64).reshape(-1, 2))
    w, h = g.width_height
    return Topology.rect(w, h, t.wrap_x if t else False, t.wrap_y if t else False)


def build(spec: SystemSpec, seed: int | None = None) -> Built:
    """Build a spec into arrays.

    Parameters
    ----------
    spec : SystemSpec
        A validated system (from :func:`neurosim.load`).
    seed : int, optional
        Overrides ``spec.seed``.

    Raises
    ------
    BuildError
        With the YAML location of the part that cannot be built.
    """
    seed = spec.seed if seed is None else seed
    groups = _build_groups(spec, seed)
    connections = {}
    for c in sorted(spec.connections, key=lambda c: c.name):
        connections[c.name] = _build_connection(spec, c, groups, seed)
    _size_rings(groups, connections)
    modules = _build_modules(spec, groups, seed)
    pool = _allocate_pool(groups)
    built = Built(spec, groups, connections, modules, pool, seed)
    bind_module_inputs(built)
    return built


def _build_groups(spec: SystemSpec, seed: int) -> dict[str, Group]:
    groups = {}
    for pname, proc in spec.processes.items():
        if proc.offset >= proc.every:
            raise BuildError("offset must be smaller than every",
                             spec.where(("processes", pname, "offset")),
                             f"processes.{pname}.offset")
        for gname, g in proc.groups.items():
            try:
                topo = topology_of(g)
            except BuildError as exc:
                raise BuildError(exc.message, spec.where(g._path + ("topology",)),
                                 ".".join(g._path + ("topology",))) from None
            if topo.size < 1:
                raise BuildError("a group needs at least one cell", spec.where(g._path),
                                 ".".join(g._path))
            groups[gname] = Group(gname, pname, g, topo, rng=stream(seed, "group", gname))
    return dict(sorted(groups.items()))


def _allocate_pool(groups: dict[str, Group]) -> np.ndarray:
    layout = [(g, s) for g in groups.values() for s in g.spec.neuron_type.cls.all_states()]
    pool = np.zeros(sum(g.size for g, _ in layout), dtype=np.float64)
    i = 0
    for g, s in layout:
        g.states[s] = pool[i:i + g.size]
        i += g.size
    return pool


def _where(spec: SystemSpec, c: ConnectionSpec, field_: str):
    return spec.where(c._path + (field_,)), ".".join(map(str, c._path + (field_,)))


def _build_connection(spec: SystemSpec, c: ConnectionSpec, groups: dict[str, Group],
                      seed: int) -> Connection:
    src, tgt = groups[c.source], groups[c.target]
    rng = stream(seed, "connection", c.name)
    pat, arb = c.component("pattern"), c.component("arborization")
    try:
        syn = expand(pat.cls, pat.params, arb.cls, arb.params, src.topology, tgt.topology, rng)
    except BuildError as exc:
        raise BuildError(f"connection '{c.name}': {exc.message}", *_where(spec, c, "pattern")) \
            from None
    fields = {}
    for f, fn in (("delay", delay_values), ("attenuation", gain_values)):
        comp = c.component(f)
        try:
            fields[f] = fn(comp.cls, comp.params, syn.dist, rng)
        except BuildError as exc:
            raise BuildError(f"connection '{c.name}': {exc.message}", *_where(spec, c, f)) \
                from None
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
    where, key = _where(spec, c, "weights")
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


def _size_rings(groups: dict[str, Group], connections: dict[str, Connection]) -> None:
    depth = {g: 0 for g in groups}
    kinds: dict[str, set] = {g: set() for g in groups}
    for conn in connections.values():
        d = int(conn.delay.max()) + 1 if conn.n else 1
        depth[conn.target.name] = max(depth[conn.target.name], d)
        kinds[conn.target.name].add(conn.kind)
    for name, g in groups.items():
        if depth[name]:
            g.rings = np.zeros((3, depth[name], g.size))
            g.input_kinds = tuple(sorted(kinds[name]))


def _build_modules(spec: SystemSpec, groups: dict[str, Group], seed: int) -> dict:
    out = {}
    for pname, proc in sorted(spec.processes.items()):
        m = proc.module
        if m is None:
            continue
        comp = m._module
        ctx = ModuleContext(name=pname, dt=spec.dt, rng=stream(seed, "module", pname))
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
                        spec.where(path, key=True), ".".join(path))
                g = groups[gname]
                if ports[port].size != g.size:
                    raise BuildError(
                        f"port '{port}' of module '{comp.type}' has {ports[port].size} cells but "
                        f"group '{gname}' has {g.size}", spec.where(path), ".".join(path))
            for port, p in ports.items():
                if side == "inputs":
                    gname = binding.get(port)
                    arrays[port] = None if gname is None else gname  # bound to act after pool
                else:
                    arrays[port] = np.zeros(p.size)
                    if port in binding:
                        groups[binding[port]].module_inputs.append(arrays[port])
        out[pname] = BoundModule(pname, module, ctx, inputs, outputs, proc.every, proc.offset)
    return out


def bind_module_inputs(built: Built) -> None:
    """Point each module input port at its group's ``act`` (after the pool exists)."""
    for bm in built.modules.values():
        for port, gname in list(bm.inputs.items()):
            if isinstance(gname, str):
                bm.inputs[port] = built.groups[gname].states["act"]
            elif gname is None:
                bm.inputs[port] = np.zeros(bm.module.inputs[port].size)


def schedule_cycle(built: Built) -> int:
    """Length of one cycle of the per-tick schedule: the lcm of the processes' ``every``."""
    cycle = 1
    for p in built.spec.processes.values():
        cycle = math.lcm(cycle, p.every)
    return cycle


def export_connectivity(built: Built) -> dict[str, dict[str, Any]]:
    """The expanded connectivity of every connection (pre, post, distance, delay, gain)."""
    return {name: {"pre": c.pre, "post": c.post, "dist": c.dist, "delay": c.delay,
                   "gain": c.gain, "weight": c.weight0}
            for name, c in built.connections.items()}
