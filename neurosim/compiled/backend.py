"""The compiled backend: the schedule's operations fused into compiled segments.

:func:`compile_schedule` replaces every run of consecutive operations that :mod:`.program`
can lower by one operation, ``Compiled[...]``, whose step is one call of
:func:`.kernels.run_segment`; the other operations (modules, event detectors, learning
connections, sigmoid and plugin groups, Record) keep their numpy steps and run between the
segments, in the same order. A system without modules, detectors or episodes whose operations
all lower, and that draws no random numbers, also gets a :class:`Stretch`: the simulator then
runs many ticks in one call of :func:`.kernels.run_stretch`, recording the due rows into the
trace's block buffers.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from ..build.layout import Batch
from ..errors import SimulationError
from ..ops import Operation
from ..schedule import PHASES
from ..types.neurons import Sigmoid
from . import kernels as K
from .program import Program

if TYPE_CHECKING:
    from ..build import Built
    from ..record import Recorder
    from ..simulator import Simulator

_PHASE = {p: i for i, p in enumerate(PHASES)}
#: ticks per call of run_stretch at most (the progress bar and Ctrl-C are seen in between)
STRETCH_TICKS = 4096


def compile_schedule(built: Built) -> None:
    """Fuse the lowerable operations of ``built.schedule`` into compiled segments, in place."""
    sched = built.schedule
    assert sched is not None, "build() makes the schedule first"
    program = Program(built)
    spans: list[list[tuple[int, int, list[Operation]] | Operation]] = []
    split = {id(b): _split_sigmoid(b) for b in built.batches if b.neuron.cls is Sigmoid}
    for ops in sched.ops:
        ops = [x for op in ops for x in (split.get(id(op.what[1]), (op,))
                                          if op.what and op.what[0] == "batch" else (op,))]
        # the groups' updates are independent of each other (each reads its own inputs):
        # the compiled ones first, so they join the inputs' segment, then the sigmoids'
        # membranes, the numpy updates (their tanh among them) and the sigmoids' outputs
        ops = sorted(ops, key=lambda op: (_PHASE[op.phase], _rank(op)))
        items: list[tuple[int, int, list[Operation]] | Operation] = []
        run: list[Operation] = []
        lo = len(program.code)
        for op in ops:
            if program.lower(op):
                run.append(op)
                continue
            if run:
                items.append((lo, len(program.code), run))
                run = []
            items.append(op)
            lo = len(program.code)
        if run:
            items.append((lo, len(program.code), run))
        spans.append(items)
    program.finish()
    sched.ops = [[x if isinstance(x, Operation) else _segment(program, *x) for x in items]
                 for items in spans]
    built.program = program
    built.stretch = Stretch.of(built, program, spans)


def _rank(op: Operation) -> int:
    """Return the place of a groups-phase operation in the compiled order (0: other phases)."""
    if op.phase != "groups":
        return 0
    kind = op.what[0] if op.what else None
    if kind == "sigmoid_pre":
        return 1
    if kind == "sigmoid_post":
        return 3
    return 0 if Program.lowers(op) else 2


def _split_sigmoid(b: Batch) -> tuple[Operation, Operation, Operation]:
    """Split a sigmoid update: membrane, k·(v − midpoint) (compiled); tanh (numpy); ½(1 + a).

    numpy's float64 tanh is its own SIMD code, which compiled code cannot call; splitting
    keeps every other step compiled and the result bit for bit the numpy path's.
    """
    names = ", ".join(g.name for g in b.groups)
    act = b.states["act"]
    reads = frozenset(f"{g.name}.{s}" for g in b.groups for s in g.states)
    writes = frozenset(f"{g.name}.{s}" for g in b.groups for s in ("vm", "act", "exc_in",
                                                                    "inh_in"))
    paths = tuple(g.spec._path for g in b.groups)

    def tanh(t: int) -> None:
        np.tanh(act, out=act)

    def compiled(t: int) -> None:  # pragma: no cover - lowered, run by its segment
        raise RuntimeError("runs inside a compiled segment")

    return (Operation(f"IntegrateGroup({names}): sigmoid membrane", "groups", compiled, reads,
                      writes, sources=paths, what=("sigmoid_pre", b)),
            Operation(f"IntegrateGroup({names}): tanh", "groups", tanh, reads,
                      frozenset({f"{g.name}.act" for g in b.groups}), sources=paths),
            Operation(f"IntegrateGroup({names}): sigmoid output", "groups", compiled, reads,
                      frozenset({f"{g.name}.act" for g in b.groups}), sources=paths,
                      what=("sigmoid_post", b)))


def _segment(program: Program, lo: int, hi: int, members: list[Operation]) -> Operation:
    """One operation running program rows lo:hi: the members' work in one compiled call.

    A CSR row split over threads is a call of its own, in its place among the rows.
    """
    draws = tuple((draw, program.rand[off:off + n])
                  for r, (draw, off, n) in sorted(program.draws.items()) if lo <= r < hi)
    code, fpar, ptr, col, val = (program.code_a, program.fpar_a, program.ptr, program.col,
                                 program.val)
    pool, ring, modout = program.built.pool, program.ring, program.built.modout
    rand, fire = program.rand, program.fire
    slot, depth = program.slot, program.depth
    failures = program.failures
    threaded = [r for r in range(lo, hi) if program.threaded(r)]
    pieces = []  # (first row, end row) of one kernel call, or (row, -1) for a threaded row
    start = lo
    for r in threaded:
        pieces += [(start, r), (r, -1)] if start < r else [(r, -1)]
        start = r + 1
    if start < hi:
        pieces.append((start, hi))
    run, run_threads = K.run_segment, K.run_csr_threads

    if len(pieces) == 1 and pieces[0][1] >= 0:  # the usual case: one call
        def step(t: int) -> None:
            for draw, out in draws:
                draw(out=out)
            r = run(code, fpar, ptr, col, val, pool, ring, modout, rand, fire, slot, depth, lo,
                    hi, t)
            if r >= 0:
                _fail(failures[r], t)
    else:
        def step(t: int) -> None:
            for draw, out in draws:
                draw(out=out)
            for a, b in pieces:
                if b < 0:
                    run_threads(code, ptr, col, val, pool, ring, slot, depth, a, t)
                    continue
                r = run(code, fpar, ptr, col, val, pool, ring, modout, rand, fire, slot, depth,
                        a, b, t)
                if r >= 0:
                    _fail(failures[r], t)

    names = ", ".join(op.name for op in members)
    reads = frozenset().union(*(op.reads for op in members))
    writes = frozenset().union(*(op.writes for op in members))
    updates = frozenset().union(*(op.updates for op in members))
    return Operation(f"Compiled[{names}]", members[0].phase, step, reads, writes, updates,
                     tuple(s for op in members for s in op.sources),
                     what=("segment", tuple(members)))


def _fail(failure: Callable[[int], None] | None, t: int) -> None:
    """Raise the error of a failing row (its numpy operation raises from the same state)."""
    if failure is not None:
        failure(t)
    raise SimulationError(f"a compiled operation failed at tick {t}")  # pragma: no cover


class Stretch:
    """Many ticks of a module-free system in one compiled call, recording the due rows."""

    def __init__(self, built: Built, program: Program, starts: np.ndarray):
        self.built, self.program, self.starts = built, program, starts
        self.every = built.spec.record.every
        self._fail = np.zeros(2, dtype=np.int64)

    @classmethod
    def of(cls, built: Built, program: Program,
           spans: list[list[tuple[int, int, list[Operation]] | Operation]]) -> Stretch | None:
        """Return the stretch runner of ``built``, or None when some tick needs Python."""
        if built.modules or built.spec.episodes is not None or built.spec.record.events:
            return None
        if program.draws or any(program.threaded(r) for r in range(len(program.code))):
            return None
        starts = [0]
        for items in spans:
            rows = [x for x in items if not isinstance(x, Operation)]
            rest = [x for x in items if isinstance(x, Operation) and x.phase != "record"]
            if rest or len(rows) > 1:
                return None
            if rows and rows[0][0] != starts[-1]:
                return None
            starts.append(rows[0][1] if rows else starts[-1])
        return cls(built, program, np.array(starts, dtype=np.int64))

    def gather(self, recorder: Recorder | None) -> np.ndarray | None:
        """Return the pool index of every recorded value, or None if one is not in the pool."""
        if recorder is None:
            return np.zeros(0, dtype=np.int64)
        pool = self.built.pool
        parts = []
        for src in recorder.sources:
            if not isinstance(src, np.ndarray) or src.base is not pool or src.dtype != pool.dtype:
                return None
            start = self.program.offset(src.reshape(-1)) if src.flags.c_contiguous else -1
            if start < 0:
                return None
            parts.append(np.arange(start, start + src.size))
        return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)

    def run(self, sim: Simulator, end: int, recorder: Recorder | None, gather: np.ndarray,
            progress: Callable[[int], None] | None) -> None:
        """Run ``sim`` from its tick to ``end`` (a failing row raises at its tick)."""
        p = self.program
        t = sim.tick
        every = self.every if recorder is not None else 0
        width = gather.size
        rows = np.empty((STRETCH_TICKS, max(1, width)))
        ticks = np.empty(STRETCH_TICKS, dtype=np.int64)
        fail = self._fail
        while t < end:
            n = min(end - t, STRETCH_TICKS)
            if recorder is not None:  # no more due rows than the recorder's block has room for
                n = min(n, recorder.free_rows * every - t % every)
                n = max(n, 1)
            fail[0] = -1
            m = K.run_stretch(p.code_a, p.fpar_a, p.ptr, p.col, p.val, self.built.pool, p.ring,
                              self.built.modout, p.rand, p.fire, p.slot, p.depth, self.starts,
                              t, n, every, gather, rows, ticks, fail)
            if recorder is not None and m:
                recorder.record_rows(ticks[:m], rows[:m, :width])
            if fail[0] >= 0:
                sim.tick = int(fail[0])
                _fail(p.failures[int(fail[1])], sim.tick)
            t += n
            sim.tick = t
            if progress is not None:
                progress(n)
