"""The simulator: runs the tick's operation list; episodes, recording and checkpoints.

One tick is the list of operations of :mod:`neurosim.schedule` for its cycle position, built
once by :func:`neurosim.build.build` and closed here by EndTick (docs/design.md §3): groups
read their inputs and update, stimuli manipulate ``act``, the NaN guard and the event
detectors run, due modules step, connections propagate and learn, due rows are recorded,
and EndTick hands out the tick's events and ends an episode or times it out.

Episodes end at a defined point: a module that calls ``ctx.end_episode(outcome)`` during
tick t makes tick t + 1 the episode's closing tick. It runs all its phases, with
``ctx.closing`` True, so every module sees what its groups carry from tick t; then the
episode ends with ``end_tick = t + 1``. A timeout ends the episode at its limit tick, unless
a closing tick is pending, which comes first.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

import numpy as np

from .build import BoundModule, Built
from .errors import ConfigError, SimulationError
from .events import EdgeDetector
from .ops import Operation
from .schedule import Schedule

if TYPE_CHECKING:
    from .record import Recorder

# 3: the pending closing tick of an episode; 2: one pool in the batched layout, one ring
CHECKPOINT_VERSION = 3
READABLE_VERSIONS = (2, 3)  # a version 2 checkpoint has no closing tick pending

EpisodeRow = tuple[int, int, int, str]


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
        assert built.schedule is not None, "build() sets the schedule"
        self.built = built
        self.spec = built.spec
        self.tick = 0
        self.episode = 0
        self.episode_start = 0
        self.episodes: list[EpisodeRow] = []
        self.recorder: Recorder | None = None
        self._started = False
        # False after the last episode ended: a continued run (a restore with more episodes)
        # starts the next episode first, as _end_episode would have
        self._open = True
        # the outcome of an episode whose closing tick is the next tick to run
        self._closing: str | None = None
        self._over = False  # set by EndTick when the last episode has ended
        sched: Schedule = built.schedule
        self.cycle = sched.cycle
        self.detectors: list[EdgeDetector] = sched.detectors
        self._modules: tuple[BoundModule, ...] = tuple(built.modules.values())
        end = self._end_tick_op()
        #: the tick's operations per cycle position, in run order: what run() executes and
        #: schedule() returns
        self.ops: list[list[Operation]] = [ops + [end] for ops in sched.ops]
        ep = self.spec.episodes
        self.episode_count = ep.count if ep else None
        self.timeout = ep.timeout if ep else None
        self.first_timeout = (ep.first_timeout or ep.timeout) if ep else None

    # --- the schedule ----------------------------------------------------------------------

    def schedule(self) -> list[tuple[int, list[Operation]]]:
        """Return one cycle of the tick's operations: (cycle position, operations in order)."""
        return list(enumerate(self.ops))

    def _end_tick_op(self) -> Operation:
        """EndTick: the tick's events out, then the closing tick, an episode's end or timeout."""
        if not self._modules and not self.detectors and self.spec.episodes is None:
            def step(t: int) -> None:
                self.tick = t + 1
            name = "EndTick"
        else:
            step = self._end_tick
            name = "EndTick(events out; closing tick, episode end, timeout)"
        return Operation(name, "end", step, frozenset({"events", "tick"}),
                         frozenset({"tick"}))

    def _end_tick(self, t: int) -> None:
        self.tick = t + 1
        for d in self.detectors:
            if d.pending:
                self._flush_detector(d)
        outcome = None
        for bm in self._modules:  # one pass per tick: the events out, the end requests taken
            ctx = bm.ctx
            if ctx.events:
                self._flush_events(bm)
            if ctx.outcome is not None:
                outcome = outcome or ctx.outcome
                ctx.outcome = None
        if self._closing is not None:  # tick t was the closing tick: the episode ends now
            closed = self._closing
            self._set_closing(None)  # a request made during the closing tick is moot
            if self._end_episode(closed):
                self._over = True
            return
        if outcome is not None:
            self._set_closing(outcome)
        elif self.timeout is not None:
            limit = self.first_timeout if self.episode == 0 else self.timeout
            if (limit is not None and self.tick - self.episode_start >= limit
                    and self._end_episode("timeout")):
                self._over = True

    def _set_closing(self, outcome: str | None) -> None:
        self._closing = outcome
        for bm in self._modules:
            bm.ctx.closing = outcome is not None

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

    def run(self, ticks: int | None = None, recorder: Recorder | None = None,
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
        assert self.built.schedule is not None
        self.built.schedule.sink = recorder.record if recorder is not None else None
        self._start()
        # the steps are taken from the list at every run, so a wrapped op.step is seen
        steps = tuple(tuple(op.step for op in ops) for ops in self.ops)
        cycle = self.cycle
        end = self.tick + ticks
        reported = self.tick
        self._over = False
        stretch = self.built.stretch
        gather = stretch.gather(recorder) if stretch is not None else None
        # the NaN guard reports; numpy need not warn
        with np.errstate(all="ignore"), _at_tick(self):
            if stretch is not None and gather is not None:  # many ticks per compiled call
                stretch.run(self, end, recorder, gather, progress)
                return "done"
            while self.tick < end:
                t = self.tick
                for step in steps[t % cycle]:
                    step(t)
                if self._over:
                    break
                if progress is not None and self.tick - reported >= 256:
                    progress(self.tick - reported)
                    reported = self.tick
        if progress is not None and self.tick > reported:
            progress(self.tick - reported)
        return "episodes" if self._over else "done"

    def finish(self) -> None:
        """Close the running episode (outcome ``"stopped"``) so the trace lists it."""
        if self.tick > self.episode_start:
            self._record_episode("stopped")

    def _flush_detector(self, d: EdgeDetector) -> None:
        if self.recorder is not None:
            for tick, kind, payload in d.pending:
                self.recorder.event(tick, self.episode, kind, payload)
        d.pending.clear()

    def _flush_events(self, bm: BoundModule) -> None:
        if self.recorder is not None:
            for tick, episode, kind, payload in bm.ctx.events:
                self.recorder.event(tick, episode, kind, payload)
        bm.ctx.events.clear()

    def _record_episode(self, outcome: str) -> None:
        rows: dict[str, np.ndarray] = {}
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

    # --- checkpoints -----------------------------------------------------------------------

    def state(self) -> dict[str, Any]:
        """Return the complete dynamic state (arrays are copies)."""
        b = self.built
        return {
            "version": CHECKPOINT_VERSION,
            "system": self.spec.name,
            "tick": self.tick, "episode": self.episode, "episode_start": self.episode_start,
            "episodes": list(self.episodes), "started": self._started, "open": self._open,
            "closing": self._closing,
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

    def set_state(self, st: dict[str, Any]) -> None:
        """Restore what :meth:`state` returned, in place (the operations stay bound)."""
        b = self.built
        # the layout names every view of the pool: a checkpoint of another system, or of a
        # build with other batches (fuse=False), has the same pool size but not the same order
        if (st.get("version") not in READABLE_VERSIONS or st.get("layout") != b.layout
                or st["pool"].shape != b.pool.shape or st["rings"].shape != b.rings.shape):
            raise ConfigError("checkpoint does not match this system (different build)")
        if st["started"] and not self._started:
            # the saved run's modules had their init (a module may bind its output arrays
            # there, as the arena does): a fresh simulator's get it before their state, or
            # what they write before their first step (a restored episode's start) would not
            # reach the groups. The restored state and outputs then overwrite what init did.
            for bm in b.modules.values():
                bm.module.init(bm.outputs)
                bm.ctx.events.clear()
        self.tick, self.episode = st["tick"], st["episode"]
        self.episode_start, self.episodes = st["episode_start"], list(st["episodes"])
        self._started = st["started"]
        self._open = st.get("open", True)
        self._set_closing(st.get("closing"))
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

    def __enter__(self) -> _at_tick:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if kind is SimulationError and "at tick" not in str(exc):
            raise SimulationError(f"{exc} at tick {self.sim.tick}") from None
