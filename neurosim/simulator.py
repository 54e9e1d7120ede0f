"""The tick loop: schedule, episodes, seeding, NaN guard, recording and checkpoints.

One tick (DESIGN §3):

1. groups due this tick integrate the previous tick's connection and module outputs;
   stimuli then manipulate ``act``;
2. modules due this tick read their input groups' ``act`` and write their output ports;
3. every connection propagates this tick's source ``act`` (with delays) and learns;
4. due states are recorded.
"""

from __future__ import annotations

import math
import pickle
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .build import Built, LinearBlock, schedule_cycle
from .errors import ConfigError, SimulationError
from .events import EdgeDetector
from .ops import (
    apply_stimulus,
    integrate_batch,
    propagate_connection,
    propagate_linear,
    read_inputs,
)

CHECKPOINT_VERSION = 2  # 2: one pool in the batched layout, one ring for all groups


class Simulator:
    """Runs a built system tick by tick.

    Parameters
    ----------
    built : Built
        The output of :func:`neurosim.build.build`.

    Examples
    --------
    >>> spec = neurosim.load("systems/examples/wta_ring.yaml")   # doctest: +SKIP
    >>> sim = Simulator(build(spec))                             # doctest: +SKIP
    >>> sim.run(100)                                             # doctest: +SKIP
    """

    def __init__(self, built: Built):
        self.built = built
        self.spec = built.spec
        self.tick = 0
        self.episode = 0
        self.episode_start = 0
        self.episodes: list[tuple[int, int, int, str]] = []
        self.recorder = None
        self._started = False
        # False after the last episode ended: a continued run (a restore with more episodes)
        # starts the next episode first, as _end_episode would have
        self._open = True
        self.cycle = schedule_cycle(built)
        self.group_ops = [integrate_batch(b) for b in built.batches]
        due = [[b for b in built.batches if k % b.every == b.offset] for k in range(self.cycle)]
        # one ReadInputs per cycle position: it runs every tick (it also clears the ring slot)
        self.input_ops = [read_inputs(built, bs) for bs in due]
        self.stim_ops = [apply_stimulus(built, i) for i in range(len(self.spec.stimuli))]
        self.conn_ops = [propagate_linear(built, x) if isinstance(x, LinearBlock)
                         else propagate_connection(built, x) for x in built.propagation]
        by_batch = dict(zip(map(id, built.batches), self.group_ops, strict=True))
        self._due_ops = [[self.input_ops[k]] + [by_batch[id(b)] for b in bs]
                         for k, bs in enumerate(due)]
        self._due_groups = [tuple(op.step for op in ops) for ops in self._due_ops]
        self._due_modules = [
            tuple(bm for bm in built.modules.values() if k % bm.every == bm.offset)
            for k in range(self.cycle)]
        self._stims = tuple(op.step for op in self.stim_ops)
        self._conns = tuple(op.step for op in self.conn_ops)
        self.detectors = [EdgeDetector(built, i) for i in range(len(self.spec.record.events))]
        ep = self.spec.episodes
        self.episode_count = ep.count if ep else None
        self.timeout = ep.timeout if ep else None
        self.first_timeout = (ep.first_timeout or ep.timeout) if ep else None

    # --- the schedule ----------------------------------------------------------------------

    def schedule(self) -> list[tuple[int, list[str]]]:
        """Return the resolved order of one cycle of the schedule: (tick, operation names)."""
        rows = []
        for k in range(self.cycle):
            ops = [op.name for op in self._due_ops[k]]
            ops += [op.name for op in self.stim_ops]
            ops += [f"StepModule({bm.process}: {bm.module.type_name})"
                    for bm in self._due_modules[k]]
            ops += [op.name for op in self.conn_ops]
            rec = self.spec.record
            if k % rec.every == 0:
                ops.append("Record")
            rows.append((k, ops))
        return rows

    # --- running ---------------------------------------------------------------------------

    def _start(self) -> None:
        if not self._started:
            self._started = True
            for bm in self.built.modules.values():
                bm.module.init(bm.outputs)
                bm.ctx.tick, bm.ctx.episode = self.tick, self.episode
                bm.module.on_episode_start(self.episode)
        elif not self._open and (self.episode_count is None
                                 or self.episode < self.episode_count):
            self._begin_episode()

    def _begin_episode(self) -> None:
        """Reset the episode state and tell the modules that episode ``self.episode`` starts."""
        self._open = True
        self.reset_episode_state()
        for bm in self.built.modules.values():
            bm.ctx.tick, bm.ctx.episode = self.tick, self.episode
            bm.module.on_episode_start(self.episode)

    def run(self, ticks: int | None = None, recorder=None,
            progress: Callable[[int], None] | None = None) -> str:
        """Run ``ticks`` ticks (default: the system's run length), or until the episodes end.

        Parameters
        ----------
        ticks : int, optional
            How many ticks to run from the current one.
        recorder : neurosim.record.Recorder, optional
            Receives rows, episodes and events.
        progress : callable, optional
            Called with the number of ticks done since the last call.

        Returns
        -------
        str
            ``"done"`` when all ticks ran, ``"episodes"`` when the last episode ended.
        """
        ticks = self.spec.run_ticks if ticks is None else ticks
        self.recorder = recorder
        self._start()
        built = self.built
        pool = built.pool
        due_groups, due_modules = self._due_groups, self._due_modules
        stims, conns, cycle = self._stims, self._conns, self.cycle
        rec_every = self.spec.record.every
        record = recorder.record if recorder is not None else None
        modules = tuple(built.modules.values())
        detectors = tuple(self.detectors)
        emit = recorder.event if recorder is not None else None
        end = self.tick + ticks
        reported = self.tick
        status = "done"
        # the NaN guard reports; numpy need not warn
        with np.errstate(all="ignore"), _at_tick(self):
            while self.tick < end:
                t = self.tick
                k = t % cycle
                for f in due_groups[k]:
                    f(t)
                for f in stims:
                    f(t)
                if not math.isfinite(pool.sum()):
                    self._raise_nonfinite(t)
                for d in detectors:
                    d.step(t, self.episode, emit)
                for bm in due_modules[k]:
                    bm.ctx.tick = t
                    bm.module.step(bm.inputs, bm.outputs)
                for f in conns:
                    f(t)
                if record is not None and t % rec_every == 0:
                    record(t)
                self.tick = t + 1
                outcome = None
                for bm in modules:
                    if bm.ctx.events:
                        self._flush_events(bm)
                    if bm.ctx.outcome is not None:
                        outcome = outcome or bm.ctx.outcome
                        bm.ctx.outcome = None
                if outcome is None and self.timeout is not None:
                    limit = self.first_timeout if self.episode == 0 else self.timeout
                    if self.tick - self.episode_start >= limit:
                        outcome = "timeout"
                if outcome is not None:
                    if self._end_episode(outcome):
                        status = "episodes"
                        break
                if progress is not None and self.tick - reported >= 256:
                    progress(self.tick - reported)
                    reported = self.tick
        if progress is not None and self.tick > reported:
            progress(self.tick - reported)
        return status

    def finish(self) -> None:
        """Close the running episode (outcome ``"stopped"``) so the trace lists it."""
        if self.tick > self.episode_start:
            self._record_episode("stopped")

    def _flush_events(self, bm) -> None:
        if self.recorder is not None:
            for tick, episode, kind, payload in bm.ctx.events:
                self.recorder.event(tick, episode, kind, payload)
        bm.ctx.events.clear()

    def _record_episode(self, outcome: str) -> None:
        rows = {}
        for bm in self.built.modules.values():
            for key, arr in (bm.module.on_episode_end(self.episode, outcome) or {}).items():
                rows[f"modules/{bm.process}/{key}"] = arr
            if bm.ctx.events:
                self._flush_events(bm)
        row = (self.episode, self.episode_start, self.tick - 1, outcome)
        self.episodes.append(row)
        if self.recorder is not None:
            self.recorder.episode(*row, rows)

    def _end_episode(self, outcome: str) -> bool:
        """Close the episode; reset what is marked ``reset: episode``. True when the run is over."""
        self._record_episode(outcome)
        self.episode += 1
        self.episode_start = self.tick
        if self.episode_count is not None and self.episode >= self.episode_count:
            self._open = False
            return True
        self._begin_episode()
        return False

    def reset_episode_state(self) -> None:
        """Zero the groups and restore the connections marked ``reset: episode``."""
        rings = self.built.rings
        for g in self.built.groups.values():
            if g.spec.reset == "episode":
                for arr in g.states.values():
                    arr.fill(0.0)
                rings[:, :, g.cells] = 0.0  # its pending inputs
        for c in self.built.connections.values():
            if c.spec.reset == "episode":
                for name, arr in c.states.items():
                    arr[:] = c.weight0 if name == "weight" else 0.0
                for h in c.history.values():
                    h.fill(0.0)

    def _raise_nonfinite(self, t: int) -> None:
        for g in self.built.groups.values():
            for name, arr in g.states.items():
                bad = ~np.isfinite(arr)
                if bad.any():
                    cell = int(np.flatnonzero(bad)[0])
                    raise SimulationError(
                        f"non-finite value ({arr[cell]}) in group '{g.name}', state '{name}', "
                        f"cell {cell}, at tick {t}")
        # the sum overflowed although every value is finite: values beyond ~1e308/N
        raise SimulationError(
            f"state values overflow (sum of all states is not finite) at tick {t}")

    # --- checkpoints -----------------------------------------------------------------------

    def state(self) -> dict:
        """Return the complete dynamic state (arrays are copies)."""
        b = self.built
        return {
            "version": CHECKPOINT_VERSION,
            "system": self.spec.name,
            "tick": self.tick, "episode": self.episode, "episode_start": self.episode_start,
            "episodes": list(self.episodes), "started": self._started, "open": self._open,
            "layout": b.layout,
            "pool": b.pool.copy(),
            "rings": b.rings.copy(),
            "group_rng": {n: g.rng.bit_generator.state for n, g in b.groups.items()},
            "connections": {n: {"states": {k: v.copy() for k, v in c.states.items()},
                                "history": {k: v.copy() for k, v in c.history.items()}}
                            for n, c in b.connections.items()},
            "modules": {n: {"state": bm.module.get_state(),
                            "outputs": {k: v.copy() for k, v in bm.outputs.items()},
                            "rng": bm.ctx.rng.bit_generator.state, "seed": bm.ctx.seed,
                            "tick": bm.ctx.tick, "episode": bm.ctx.episode}
                        for n, bm in b.modules.items()},
            "detectors": [d.above for d in self.detectors],
        }

    def set_state(self, st: dict) -> None:
        """Restore what :meth:`state` returned, in place (the operations stay bound)."""
        b = self.built
        # the layout names every view of the pool: a checkpoint of another system, or of a
        # build with other batches (fuse=False), has the same pool size but not the same order
        if (st.get("version") != CHECKPOINT_VERSION or st.get("layout") != b.layout
                or st["pool"].shape != b.pool.shape or st["rings"].shape != b.rings.shape):
            raise ConfigError("checkpoint does not match this system (different build)")
        self.tick, self.episode = st["tick"], st["episode"]
        self.episode_start, self.episodes = st["episode_start"], list(st["episodes"])
        self._started = st["started"]
        self._open = st.get("open", True)
        np.copyto(b.pool, st["pool"])
        np.copyto(b.rings, st["rings"])
        for n, s in st["group_rng"].items():
            b.groups[n].rng.bit_generator.state = s
        for n, cs in st["connections"].items():
            c = b.connections[n]
            for k, v in cs["states"].items():
                np.copyto(c.states[k], v)
            for k, v in cs["history"].items():
                np.copyto(c.history[k], v)
        for n, ms in st["modules"].items():
            bm = b.modules[n]
            bm.module.set_state(ms["state"])
            for k, v in ms["outputs"].items():
                np.copyto(bm.outputs[k], v)
            bm.ctx.rng.bit_generator.state = ms["rng"]
            bm.ctx.seed = ms.get("seed", bm.ctx.seed)  # its named streams continue as well
            bm.ctx.tick, bm.ctx.episode = ms["tick"], ms["episode"]
        for d, above in zip(self.detectors, st.get("detectors", []), strict=False):
            d.above = above

    def save(self, path: str | Path) -> None:
        """Write a checkpoint file (a pickle: load only checkpoints you trust)."""
        path = Path(path)
        tmp = path.with_suffix(path.suffix + ".tmp")
        with open(tmp, "wb") as f:
            pickle.dump(self.state(), f, protocol=pickle.HIGHEST_PROTOCOL)
        tmp.replace(path)

    def restore(self, path: str | Path) -> None:
        """Continue from a checkpoint written by :meth:`save` for the same system."""
        try:
            with open(path, "rb") as f:
                st = pickle.load(f)
        except (OSError, pickle.UnpicklingError, EOFError) as exc:
            raise ConfigError(f"cannot read checkpoint {path}: {exc}") from None
        self.set_state(st)


class _at_tick:
    """Context manager adding the current tick to SimulationErrors raised inside the loop."""

    def __init__(self, sim: Simulator):
        self.sim = sim

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb):
        if kind is SimulationError and "at tick" not in str(exc):
            raise SimulationError(f"{exc} at tick {self.sim.tick}") from None
        return False
