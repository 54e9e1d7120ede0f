"""Lowering: the tick's operations into rows of the compiled program (:mod:`.kernels`).

:meth:`Program.lower` turns one operation into program rows, or returns False when only its
numpy step can run it: a module, an event detector, a plugin neuron or synapse type, a second
module port into one group. Those run as they are, between compiled segments, and so does the
``tanh`` of a sigmoid (numpy's float64 tanh is its own SIMD code, which compiled code cannot
call: the result would differ in the last bit; see ``backend._split_sigmoid``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..build.layout import Batch
from ..errors import BuildError
from ..ops.connections import output_sums
from ..ops.groups import InputPlan, raise_nonfinite
from ..types.neurons import IntegrateFire, LinearThreshold, PyramidalApicalShunt, RandomSpike
from ..types.synapses import ApicalShunt, Hebbian
from . import kernels as K
from .jit import set_threads

if TYPE_CHECKING:
    from ..build import Built, Connection, LinearBlock
    from ..ops import Operation

#: a callable raising the error of a program row that must fail, given the tick
Failure = Callable[[int], None]
#: a connection's synapses (per delay) from which its rows are split over threads, if any
THREADED_SYNAPSES = 50_000
#: the neuron types with a compiled update (the exact classes: a subclass may change the step)
COMPILED_TYPES = (LinearThreshold, IntegrateFire, RandomSpike, PyramidalApicalShunt)
COMPILED_SYNAPSES = (Hebbian, ApicalShunt)


class Program:
    """The rows of every compiled operation of a built system, and the arrays they index."""

    def __init__(self, built: Built):
        self.built = built
        self.n = built.n_cells
        self.threads = set_threads(built.spec.threads) if built.spec.threads > 1 else 1
        self.code: list[list[int]] = []
        self.fpar: list[list[float]] = []
        self.failures: list[Failure | None] = []
        self._ptr: list[np.ndarray] = []
        self._col: list[np.ndarray] = []
        self._val: list[np.ndarray] = []
        self._n_ptr = self._n_val = self._n_rand = 0
        #: (draw, offset, n): this tick's uniform draws of the groups with a mask, per row
        self.draws: dict[int, tuple[Callable[..., Any], int, int]] = {}
        #: what an operation listed at several cycle positions placed in val once (by key)
        self._placed: dict[tuple[str, int], Any] = {}
        #: (owner dict, key, offset, shape): states that live in ``val`` once it exists
        self._moved: list[tuple[dict[str, np.ndarray], str, int, tuple[int, ...]]] = []

    # -- assembling -------------------------------------------------------------------------

    def offset(self, view: np.ndarray) -> int:
        """Return the index of a contiguous view of the pool in the pool."""
        pool = self.built.pool
        assert view.base is pool or view is pool, "a view of the pool"
        return (view.ctypes.data - pool.ctypes.data) // pool.itemsize

    def emit(self, op: int, ints: tuple[int, ...], floats: tuple[float, ...] = (),
             failure: Failure | None = None) -> int:
        """Append one row; return its index."""
        self.code.append([op, *ints] + [0] * (K.WIDTH - 1 - len(ints)))
        self.fpar.append([*floats] + [0.0] * (K.FWIDTH - len(floats)))
        self.failures.append(failure)
        return len(self.code) - 1

    def values(self, arr: np.ndarray, cols: np.ndarray | None = None) -> int:
        """Append values to ``val`` (and their column indices, 0 if none); return the start."""
        start = self._n_val
        v = np.ascontiguousarray(arr, dtype=np.float64).ravel()
        if cols is not None and cols.size and int(cols.max()) >= 2**32:  # col is uint32
            raise BuildError("the system is too large for the compiled backend's 32-bit "
                             "indices (choose backend: numpy)")
        self._val.append(v)
        self._col.append(np.zeros(v.size, np.uint32) if cols is None else cols.astype(np.uint32))
        self._n_val += v.size
        return start

    def matrix(self, indptr: np.ndarray, indices: np.ndarray, data: np.ndarray
               ) -> tuple[int, int, int]:
        """Append a CSR matrix's non-empty rows (see :func:`.kernels._csr_rows`).

        Returns the offsets in ``ptr`` of their entry pointers and of their row indices, and
        their number.
        """
        e0 = np.uint64(self.values(data, indices))
        rows = np.flatnonzero(np.diff(indptr))
        starts = np.append(indptr[rows], indptr[-1]).astype(np.uint64) + e0
        p0 = self._n_ptr
        self._ptr += [starts, rows.astype(np.uint64)]
        self._n_ptr += 2 * rows.size + 1
        return p0, p0 + rows.size + 1, int(rows.size)

    def draw_into(self, row: int, rng: np.random.Generator, n: int) -> int:
        """Reserve ``n`` draws of ``rng``, made before row ``row`` runs; return their offset."""
        off = self._n_rand
        self.draws[row] = (rng.random, off, n)
        self._n_rand += n
        return off

    def finish(self) -> None:
        """Freeze the rows into the arrays the kernels take."""
        def cat(parts: list[np.ndarray], dtype: type) -> np.ndarray:
            return np.concatenate(parts).astype(dtype) if parts else np.zeros(1, dtype=dtype)

        self.code_a = np.array(self.code, dtype=np.int64).reshape(-1, K.WIDTH)
        self.fpar_a = np.array(self.fpar, dtype=np.float64).reshape(-1, K.FWIDTH)
        self.ptr = cat(self._ptr, np.uint64)
        self.col = cat(self._col, np.uint32)  # aligned with val: entry k is (col[k], val[k])
        self.val = cat(self._val, np.float64)
        for owner, key, off, shape in self._moved:  # the states live in val from now on
            owner[key] = self.val[off:off + int(np.prod(shape))].reshape(shape)
        self.rand = np.zeros(max(1, self._n_rand))
        self.fire = np.zeros(max([1] + [b.size for b in self.built.batches]), dtype=np.bool_)
        self.ring = self.built.rings.reshape(-1)  # a view: the rings are C-contiguous
        self.slot = 3 * self.n
        self.depth = self.built.rings.shape[0]

    def threaded(self, row: int) -> bool:
        """Whether program row ``row`` is a CSR split over threads (run on its own)."""
        return self.code[row][0] == K.CSR and bool(self.code[row][8])

    # -- lowering ---------------------------------------------------------------------------

    @staticmethod
    def lowers(op: Operation) -> bool:
        """Whether :meth:`lower` can turn ``op`` into program rows."""
        kind, obj = op.what if op.what else (None, None)
        if kind == "inputs":
            return not obj.extra
        if kind == "batch":
            return obj.neuron.cls in COMPILED_TYPES
        if kind == "learning":
            return obj.spec.component("synapse").cls in COMPILED_SYNAPSES and len(obj.feedback) == 1
        return kind in ("stimulus", "guard", "linear", "sigmoid_pre", "sigmoid_post")

    def lower(self, op: Operation) -> bool:
        """Append the rows of ``op``; False (nothing appended) when only its step can run it."""
        if not self.lowers(op):
            return False
        kind, obj = op.what
        if kind == "inputs":
            self._inputs(obj)
        elif kind == "batch":
            self._batch(obj, op)
        elif kind == "stimulus":
            self._stimulus(obj)
        elif kind == "sigmoid_pre":
            p = obj.neuron.params
            s = {name: self.offset(arr) for name, arr in obj.states.items()}
            self.emit(K.SIGMOID_PRE, (s["exc_in"], s["inh_in"], s["vm"], s["act"], obj.size,
                                      K.CLIP if p.clip else 0),
                      (p.exc_gain, p.inh_gain, p.persistence, p.vm_min, p.vm_max, p.midpoint,
                       2.0 * p.slope))  # k as Sigmoid.make_step computes it
        elif kind == "sigmoid_post":
            self.emit(K.SIGMOID_POST, (self.offset(obj.states["act"]), obj.size))
        elif kind == "guard":
            groups = tuple(self.built.groups.values())
            self.emit(K.GUARD, (self.built.pool.size,),
                      failure=lambda t: raise_nonfinite(groups, t))
        elif kind == "learning":
            self._learning(obj)
        else:
            self._linear(obj)
        return True

    def _inputs(self, plan: InputPlan) -> None:
        n = self.n
        copies = [(k * n + cs.start, cs.stop - cs.start) for ks, cs in plan.copies
                  for k in range(ks.start, ks.stop)]
        clears = [] if plan.clear is None else [
            (k * n + plan.clear[1].start, plan.clear[1].stop - plan.clear[1].start)
            for k in range(plan.clear[0].start, plan.clear[0].stop)]
        if copies == clears:  # the usual case: every cell anything feeds is due
            for off, size in copies:
                self.emit(K.MOVE, (off, size))
        else:
            for off, size in copies:
                self.emit(K.COPY, (off, size))
            for off, size in clears:
                self.emit(K.CLEAR, (off, size))
        for a, z in plan.adds:
            self.emit(K.ADD, (a, a, z - a))

    def _batch(self, b: Batch, op: Operation) -> None:
        cls = b.neuron.cls
        p: Any = b.neuron.params  # the Params model of one of COMPILED_TYPES
        s = {name: self.offset(arr) for name, arr in b.states.items()}
        n = b.size
        if cls in (LinearThreshold, IntegrateFire, RandomSpike):
            prob = float(p.probability)
            flags = (K.CLIP if getattr(p, "clip", False) else 0) | (K.NEVER if prob == 0 else 0)
            masked = 0.0 < prob < 1.0
            row = len(self.code)
            rand = self.draw_into(row, b.rng, n) if masked else -1
            cut = 1.0 - prob
            if cls is RandomSpike:
                self.emit(K.RANDOM_SPIKE, (s["act"], n, rand, flags),
                          (p.spike_amplitude, 0, 0, 0, 0, 0, cut))
                return
            height, drop = 0.0, 0.0
            if cls is IntegrateFire:
                if p.documented_spike:
                    height, drop = p.spike_amplitude, p.reset
                else:  # IQR's code rule, as IntegrateFire.make_step computes it
                    height = 1.0
                    drop = p.reset / p.spike_amplitude if p.spike_amplitude != 0.0 else 0.0
            opcode = K.LINEAR_THRESHOLD if cls is LinearThreshold else K.INTEGRATE_FIRE
            self.emit(opcode, (s["exc_in"], s["inh_in"], s["vm"], s["act"], n, rand, flags),
                      (p.exc_gain, p.inh_gain, p.persistence, p.vm_min, p.vm_max, p.threshold,
                       cut, height, drop))
            return
        if cls is PyramidalApicalShunt:
            self.emit(K.PYRAMIDAL, (s["exc_in"], s["inh_in"], s["mod_in"], s["vm"], s["act"],
                                    s["shunt"], s["backprop"], n),
                      (p.persistence, p.threshold, p.reset), failure=op.step)

    def _stimulus(self, i: int) -> None:
        spec = self.built.spec.stimuli[i]
        act = self.built.groups[spec.group].states["act"]
        values = np.broadcast_to(np.asarray(spec.values, dtype=np.float64).ravel(), act.shape)
        mode = {"clamp": K.CLAMP, "add": K.ADD_TO, "multiply": K.MULTIPLY}[spec.mode]
        last = -1 if spec.to_tick is None else spec.to_tick
        key = ("stimulus", i)  # listed at every cycle position; its values placed once
        if key not in self._placed:
            self._placed[key] = self.values(values)
        self.emit(K.STIMULUS, (self.offset(act), act.size, self._placed[key], spec.from_tick,
                               last, spec.every, mode))

    def _learning(self, c: Connection) -> None:
        """Emit the synapses' rule (one LEARN row), then their outputs per delay (CSR rows).

        The connection's arrays are placed in ``val`` once (its weights and feedback ring live
        there from then on), however many cycle positions list it.
        """
        if c.n == 0:
            return
        syn = c.spec.component("synapse")
        p: Any = syn.params
        ((fb, state),) = c.feedback.items()
        src = c.target.states[state]
        size, depth = c.target.size, int(c.delay.max()) + 1
        key = ("learning", id(c))
        if key not in self._placed:
            pre = self.values(np.zeros(c.n), self.offset(c.source.states["act"]) + c.pre)
            post = self.values(np.zeros(c.n), c.post)
            lag = self.values(np.zeros(c.n), c.delay)
            hist = -1
            if depth > 1:
                hist = self.values(c.history[fb])
                self._moved.append((c.history, fb, hist, c.history[fb].shape))
            out = self.values(np.zeros(c.n))
            w = out
            if syn.cls is Hebbian:
                w = self.values(c.states["weight"])
                self._moved.append((c.states, "weight", w, (c.n,)))
            sums = [(lag_1, m.nnz, self.matrix(m.indptr, m.indices, m.data))
                    for lag_1, m in output_sums(c)]
            self._placed[key] = (pre, post, lag, hist, out, w, sums)
        pre, post, lag, hist, out, w, sums = self._placed[key]
        if syn.cls is Hebbian:
            flags = ((K.HAS_MIN if p.w_min is not None else 0)
                     | (K.HAS_MAX if p.w_max is not None else 0) | (K.DECAY if p.decay else 0))
            floats = (p.learning_rate, p.decay, p.w_min or 0.0, p.w_max or 0.0)
            rule = K.HEBBIAN
        else:
            flags, floats, rule = 0, (0.0, 0.0, 0.0, 0.0), K.SHUNT
        self.emit(K.LEARN, (c.n, pre, post, lag, self.offset(src), size, depth, hist, w, out,
                            rule, flags), floats)
        row0 = c.kind * self.n + c.target.cells.start
        for lag_1, nnz, (p0, r0, rows) in sums:
            self.emit(K.CSR, (p0, r0, rows, row0, out, lag_1, 1,
                              int(self.threads > 1 and nnz >= THREADED_SYNAPSES)))

    def _linear(self, block: LinearBlock) -> None:
        x0 = self.offset(self.built.act)
        for term in block.terms:
            m = term.matrix
            key = ("matrix", id(m))  # placed once, whatever cycle positions list it
            if key not in self._placed:
                self._placed[key] = self.matrix(m.indptr, m.indices, m.data)
            p0, r0, rows = self._placed[key]
            self.emit(K.CSR, (p0, r0, rows, term.row0, x0 + term.col0, 1 + term.delay, 0,
                              int(self.threads > 1 and m.nnz >= THREADED_SYNAPSES)))
