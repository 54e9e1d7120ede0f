"""Build: turn a validated spec into flat arrays and one checked list of operations.

The simulator sees only what this returns (docs/design.md §2): the pool of group states laid
out by :mod:`.layout`, the connections and their CSR matrices of :mod:`.connections`, the
modules bound to groups of :mod:`.modules`, and the tick's operations of
:mod:`neurosim.schedule`, whose declared reads and writes are checked here.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import NeurosimError
from ..spec.schema import KeyPath, SystemSpec
from .connections import (
    KIND_INDEX,
    Connection,
    LinearBlock,
    LinearTerm,
    build_connection,
    export_connectivity,
    propagation,
)
from .estimate import check_fits, estimate
from .layout import (
    INPUT_STATES,
    Batch,
    Group,
    Layout,
    allocate_pool,
    batch_groups,
    batchable,
    build_groups,
    schedule_cycle,
    topology_of,
)
from .modules import BoundModule, build_modules

if TYPE_CHECKING:
    from ..schedule import Schedule

__all__ = ["INPUT_STATES", "KIND_INDEX", "Batch", "BoundModule", "Built", "Connection", "Group",
           "LinearBlock", "LinearTerm", "batchable", "build", "export_connectivity",
           "schedule_cycle", "topology_of"]


@dataclass
class Built:
    """Everything the simulator needs: arrays, modules, operations and the spec they came from."""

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
    layout: Layout = ()  # (group, state, start, stop) of every view: checks checkpoints
    schedule: Schedule | None = None  # the tick's operations, set last by build()
    backend: str = "numpy"  # "numpy" or "compiled" (docs/design.md §3)
    program: Any = None  # the compiled backend's program (neurosim.compiled.program)
    stretch: Any = None  # its runner of many module-free ticks in one call, if it has one

    @property
    def n_cells(self) -> int:
        """Number of cells of all groups, N."""
        return int(self.modout.shape[0])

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
        return float(self.spec.dt)


def build(spec: SystemSpec, seed: int | None = None, fuse: bool = True,
          backend: str | None = None, threads: int | None = None) -> Built:
    """Build a spec into arrays and the tick's operations.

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
    backend : {"numpy", "compiled"}, optional
        Overrides ``spec.backend`` (see :func:`neurosim.compiled.resolve_backend`).
    threads : int, optional
        Overrides ``spec.threads``: threads for the compiled backend's large connections.

    Raises
    ------
    BuildError
        With the YAML location of the part that cannot be built, or of two operations that
        would both assign one state in one phase of a tick; also before anything is
        allocated when the estimate of :mod:`.estimate` exceeds the memory available.
    NeurosimError
        When memory runs out all the same, naming the part being built.
    """
    from ..compiled import resolve_backend
    from ..compiled.backend import compile_schedule  # it imports the operations, as below
    from ..schedule import make_schedule

    seed = spec.seed if seed is None else seed
    if threads is not None:
        spec = spec.model_copy(update={"threads": threads})
    check_fits(spec, estimate(spec))
    groups = build_groups(spec, seed)
    batches = batch_groups(spec, groups, fuse)
    with _out_of_memory(spec, f"the states of {sum(g.size for g in groups.values()):,} cells"):
        pool, layout, n_cells = allocate_pool(batches)
    connections = {}
    for c in sorted(spec.connections, key=lambda c: c.name):
        with _out_of_memory(spec, f"connection '{c.name}'", c._path):
            connections[c.name] = build_connection(spec, c, groups, seed)
    depth = max([int(c.delay.max()) + 1 for c in connections.values() if c.n] + [1])
    with _out_of_memory(spec, f"the input rings of {n_cells:,} cells × {depth} delays"):
        rings = np.zeros((depth, 3, n_cells))
    built = Built(spec, groups, connections, {}, pool, seed, batches=batches,
                  rings=rings, modout=np.zeros(n_cells), fuse=fuse, layout=layout)
    built.modules = build_modules(spec, groups, built.modout, seed)
    built.propagation = propagation(list(connections.values()), n_cells, fuse)
    built.schedule = make_schedule(built)
    built.backend = resolve_backend(backend or spec.backend, spec)
    if built.backend == "compiled":
        compile_schedule(built)
    return built


@contextmanager
def _out_of_memory(spec: SystemSpec, what: str, path: KeyPath = ()) -> Iterator[None]:
    """Turn a MemoryError while ``what`` is built into an error that names it (exit 1)."""
    try:
        yield
    except MemoryError as exc:
        where = f" ({spec.where(path)})" if path else ""
        raise NeurosimError(f"out of memory building {what}{where}: {exc}; the estimate "
                            "was within the limit (see NEUROSIM_MEMORY_LIMIT)") from None
