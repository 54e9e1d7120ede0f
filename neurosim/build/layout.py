"""Layout: groups, batches and the one pool of states (docs/design.md §2).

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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import BuildError
from ..seeding import stream
from ..spec.schema import Component, GroupSpec, SystemSpec
from ..types.topology import MAX_SITE, Topology

INPUT_STATES = ("exc_in", "inh_in", "mod_in")
Layout = tuple[tuple[str, str, int, int], ...]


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
    rng: np.random.Generator = field(default_factory=np.random.default_rng)  # build: by name

    @property
    def size(self) -> int:
        """Number of cells."""
        return int(self.topology.size)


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


def topology_of(g: GroupSpec) -> Topology:
    """Return the lattice of a group spec."""
    t = g.topology
    if t is not None and t.type == "sparse":
        try:
            points = np.asarray(t.points or [], dtype=np.int64).reshape(-1, 2)
        except OverflowError:
            raise BuildError(f"sparse site coordinates must be at most {MAX_SITE:,} "
                             "(IQR's int)") from None
        return Topology.sparse(points)
    w, h = g.width_height
    return Topology.rect(w, h, t.wrap_x if t else False, t.wrap_y if t else False)


def build_groups(spec: SystemSpec, seed: int) -> dict[str, Group]:
    """Return the groups of all processes, by name, each with its own random stream."""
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
    # probability 1 or 0 is how the built-in types say "no draw" (docs/iqr.md §2): see make_mask
    return not cls.uses_rng or getattr(p, "probability", None) in (0.0, 1.0)


def _params_key(neuron: Component) -> tuple[Any, ...]:
    # repr keeps 0.0 and -0.0 apart: merging them could change the sign of a zero somewhere
    return (neuron.cls, tuple((k, repr(v)) for k, v in sorted(neuron.params.model_dump().items())))


def batch_groups(spec: SystemSpec, groups: dict[str, Group], fuse: bool) -> list[Batch]:
    """Partition the groups into batches, in the global cell order."""
    keyed: dict[tuple[Any, ...], list[Group]] = {}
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


def allocate_pool(batches: list[Batch]) -> tuple[np.ndarray, Layout, int]:
    """Place every batch and group in the cell order and every state in one pool.

    Returns the pool, its layout (group, state, start, stop) and the number of cells N.
    """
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
    layout: list[tuple[str, str, int, int]] = []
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


def schedule_cycle(spec: SystemSpec) -> int:
    """Length of one cycle of the per-tick schedule: the lcm of the processes' ``every``."""
    cycle = 1
    for p in spec.processes.values():
        cycle = math.lcm(cycle, p.every)
    return cycle

