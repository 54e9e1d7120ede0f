"""The tick as one ordered list of operations, built once and checked (docs/design.md §3).

Per position k of the cycle (the lcm of the processes' ``every``), :func:`make_schedule`
lists the operations due at ticks t with t mod cycle = k, in the order of :data:`PHASES`:

``inputs``       ReadInputs: the due groups take their ring slot and module outputs
``groups``       IntegrateGroup(s): the due groups' neuron updates
``stimuli``      ApplyStimulus: clamp / add / multiply ``act`` (each decides its own ticks)
``guard``        CheckFinite: the NaN guard over the whole pool
``events``       DetectEdge: the ``record.events`` detectors
``modules``      StepModule: the due modules read their inputs, write their ports
``connections``  PropagateLinear / PropagateConnection: into the ring, learning
``record``       Record: the due rows of the trace
``end``          EndTick: added by the simulator (events out, the episode's end, timeouts)

The simulator's loop runs ``op.step(t)`` of the list at ``t % cycle`` and nothing else;
``neurosim schedule`` prints the same list. Every operation declares the states it reads,
assigns (``writes``) and accumulates into (``updates``); :func:`check` refuses two operations
that assign one state in one phase at a tick both act on, and names of states no part of the
system has.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from itertools import combinations
from typing import TYPE_CHECKING

from .build.connections import LinearBlock
from .build.layout import schedule_cycle
from .errors import BuildError, Location
from .events import EdgeDetector
from .ops import (
    Operation,
    Ticks,
    apply_stimulus,
    check_finite,
    integrate_batch,
    port,
    propagate_connection,
    propagate_linear,
    read_inputs,
    ring,
    step_module,
    synapses,
)

if TYPE_CHECKING:
    from .build import Built
    from .spec.schema import SystemSpec

PHASES = ("inputs", "groups", "stimuli", "guard", "events", "modules", "connections", "record",
          "end")


@dataclass
class Schedule:
    """The operations of one cycle of ticks, in run order, and what they deliver to.

    Attributes
    ----------
    cycle : int
        Number of cycle positions (the lcm of the processes' ``every``).
    ops : list of list of Operation
        ``ops[k]``: the operations run at every tick t with t mod cycle = k, in order.
    detectors : list of EdgeDetector
        The ``record.events`` detectors (their pending events and edge states).
    sink : callable or None
        Where Record delivers a due row (``Recorder.record``); set by the simulator per run.
    """

    cycle: int
    ops: list[list[Operation]]
    detectors: list[EdgeDetector]
    sink: Callable[[int], None] | None = None


def make_schedule(built: Built) -> Schedule:
    """Build the tick's operations once and check their declared reads and writes.

    Raises
    ------
    BuildError
        Two operations assign one state in one phase of a tick, or an operation names a
        state the system does not have.
    """
    spec = built.spec
    cycle = schedule_cycle(spec)
    integrate = {id(b): integrate_batch(b) for b in built.batches}
    stimuli = [apply_stimulus(built, i) for i in range(len(spec.stimuli))]
    detectors = [EdgeDetector(built, i) for i in range(len(spec.record.events))]
    modules = {name: step_module(bm) for name, bm in built.modules.items()}
    conns = [propagate_linear(built, x) if isinstance(x, LinearBlock)
             else propagate_connection(built, x) for x in built.propagation]
    schedule = Schedule(cycle, [], detectors)
    record = _record(built, schedule)
    guard = [check_finite(built)]
    events = [d.operation() for d in detectors]
    for k in range(cycle):
        due = [b for b in built.batches if k % b.every == b.offset]
        # ReadInputs runs at every position, due groups or not: it also clears the ring slot
        schedule.ops.append(
            [read_inputs(built, due)] + [integrate[id(b)] for b in due] + stimuli + guard
            + events + [modules[n] for n, bm in built.modules.items() if k % bm.every == bm.offset]
            + conns + [record])
    check(schedule.ops, built)
    return schedule


def _record(built: Built, schedule: Schedule) -> Operation:
    """Record: hand the due tick to the run's recorder (which copies the recorded states)."""
    rec = built.spec.record
    every = rec.every

    if every == 1:
        def step(t: int) -> None:
            sink = schedule.sink
            if sink is not None:
                sink(t)
    else:
        def step(t: int) -> None:
            sink = schedule.sink
            if sink is not None and t % every == 0:
                sink(t)

    reads = {f"{g}.{s}" for g, states in rec.groups.items() for s in _names(states)}
    reads |= {synapses(c, s) for c, states in rec.connections.items() for s in _names(states)}
    wanted = rec.modules if rec.modules is not None else list(built.modules)
    reads |= {f"module({p})" for p in wanted}
    name = "Record" if every == 1 else f"Record(every {every} ticks)"
    return Operation(name, "record", step, frozenset(reads), updates=frozenset({"trace"}),
                     sources=(("record",),))


def _names(states: str | Iterable[str]) -> list[str]:
    return [states] if isinstance(states, str) else list(states)


def known_states(built: Built) -> set[str]:
    """Return the name of every state of the system an operation may read or write."""
    names = {f"{g.name}.{s}" for g in built.groups.values() for s in g.states}
    names |= {ring(g) for g in built.groups}
    names |= {synapses(c.name, s) for c in built.connections.values() for s in c.states}
    for p, bm in built.modules.items():
        names |= {port(p, n) for n in bm.outputs} | {f"module({p})"}
    return names | {"events", "trace", "tick"}


def check(ops: list[list[Operation]], built: Built) -> None:
    """Check the declared states of every operation of a cycle (docs/design.md §2).

    Every state read, written or updated must exist, and no two operations of one phase
    may both assign (``writes``) one state at a tick both act on: the second would silently
    overwrite the first. Accumulations (``updates``) may have any number of writers.

    Raises
    ------
    BuildError
        Naming both operations and their YAML locations.
    """
    spec = built.spec
    known = known_states(built)
    cycle = len(ops)
    for k, due in enumerate(ops):
        writers: dict[tuple[str, str], list[Operation]] = {}
        for op in due:
            for verb, states in (("reads", op.reads), ("writes", op.writes),
                                 ("updates", op.updates)):
                for s in sorted(states - known):
                    raise BuildError(f"operation {op.name} {verb} '{s}', which this system does "
                                     "not have", *_at(spec, op))
            for s in op.writes:
                writers.setdefault((op.phase, s), []).append(op)
        for (phase, state), ws in writers.items():
            for a, b in combinations(ws, 2):
                t = _when(a, k, cycle).meets(_when(b, k, cycle))
                if t is not None:
                    where_a, key_a = _at(spec, a)
                    raise BuildError(
                        f"{a.name} ({key_a}, {where_a}) and {b.name} both assign '{state}' in "
                        f"the {phase} phase of tick {t}: the second would overwrite the first "
                        "(let them act on different ticks, or merge them)", *_at(spec, b))


def _when(op: Operation, k: int, cycle: int) -> Ticks:
    """Return the ticks an operation listed at cycle position ``k`` acts on."""
    if op.ticks is not None:
        return op.ticks  # it is listed at every position and picks its ticks itself
    return Ticks(k, None, cycle)


def _at(spec: SystemSpec, op: Operation) -> tuple[Location, str]:
    """Return (location, dotted key) of the operation's first YAML source."""
    if not op.sources:
        return spec.where(()), op.name
    return spec.at(op.sources[0])


def flat(ops: Iterable[Operation]) -> list[Operation]:
    """Return the operations with each compiled segment replaced by the operations it fuses."""
    out: list[Operation] = []
    for op in ops:
        out.extend(op.what[1] if op.what and op.what[0] == "segment" else (op,))
    return out


def format_schedule(name: str, schedule: list[list[Operation]]) -> str:
    """Return the printout of ``neurosim schedule``: one numbered list per cycle position."""
    cycle = len(schedule)
    lines = [f"# {name}: one cycle of {cycle} tick(s); phases: {', '.join(PHASES)}"]
    for k, ops in enumerate(schedule):
        lines.append(f"tick {k} (mod {cycle}):")
        for i, op in enumerate(ops, 1):
            if op.what and op.what[0] == "segment":  # the compiled backend's fused operations
                lines.append(f"  {i:3d}. {'compiled':<12s} one call of:")
                lines += [f"         {m.phase:<12s} {m.name}" for m in op.what[1]]
            else:
                lines.append(f"  {i:3d}. {op.phase:<12s} {op.name}")
    return "\n".join(lines)
