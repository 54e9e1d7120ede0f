"""A live run for the page: the simulator in the session thread, steered between ticks.

Without commands the run is exactly ``neurosim run``'s: the same build and the same simulator
stepped in runs of ticks (a run of ticks ends between two ticks, which changes nothing), and
the trace written by the same recorder. Parameter changes and clamps rebuild the system
(:mod:`.edits`) and carry the run over to it; the recorder, if one is writing, continues into
the same file from the new build's arrays.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..build import Built, build
from ..errors import ConfigError
from ..record import Recorder
from ..runner import make_recorder
from ..simulator import Simulator
from ..spec.load import dump
from ..spec.schema import SystemSpec
from .edits import Edits, carry, clamp_stimuli
from .session import CommandError, Session
from .system import describe, group_fields, panels

__all__ = ["LiveSession"]

MODES = ("clamp", "add", "multiply")


@dataclass(frozen=True)
class Clamp:
    """A state manipulation made from the page and the ``stimuli:`` entries that do it."""

    clamp_id: int
    group: str
    mode: str
    value: Any
    until: int | None
    entries: tuple[dict[str, Any], ...]

    def as_json(self) -> dict[str, Any]:
        """Return its entry of the status."""
        return {"clamp_id": self.clamp_id, "group": self.group, "mode": self.mode,
                "value": self.value, "until": self.until}


class LiveSession(Session):
    """A system run for the page.

    Parameters
    ----------
    spec : SystemSpec
        The system, loaded and validated as ``neurosim run`` loads it.
    file : str
        Its file (for the page and the default trace names).
    built : Built, optional
        ``build(spec)``, when the caller built it already (to fail before serving).
    """

    mode = "live"

    def __init__(self, spec: SystemSpec, file: str, built: Built | None = None) -> None:
        super().__init__()
        self.file = file
        self.edits = Edits(spec)
        self.clamps: dict[int, Clamp] = {}
        self._next_clamp = 1
        self.recorder: Recorder | None = None
        self.record_path: Path | None = None
        self.version = 0
        self._install(Simulator(built if built is not None else build(spec)))

    # --- the system ------------------------------------------------------------------------

    def _install(self, sim: Simulator) -> None:
        """Make ``sim`` the running simulator; describe its build for the page."""
        self.sim = sim
        self.built = sim.built
        self.spec = sim.built.spec
        self._groups = group_fields(self.built)
        self._arrays = {f"groups/{n}/{s}": a for n, g in self.built.groups.items()
                        for s, a in g.states.items()}
        self._panels = panels(self.built)
        self._describe()

    def _describe(self) -> None:
        """Describe the system for ``/api/system``, then say so (the status's ``version``)."""
        self._system = describe(self.built, self.file, self.mode, self.spec.run_ticks, 1,
                                self.field_shapes(), self.edits.params.values(), self._panels)
        self.version += 1  # after: a page that sees the new version fetches the new system

    def _carried(self, spec: SystemSpec) -> Simulator:
        """Return a build of ``spec`` continuing the run from the current tick (may raise)."""
        sim = Simulator(build(spec))
        carry(self.sim, sim)
        return sim

    def _adopt(self, sim: Simulator) -> None:
        """Run ``sim`` from now on (what :meth:`_carried` returned); a recording follows it."""
        if self.recorder is not None:
            self.recorder.rebind(make_recorder(sim.built, self.recorder.path).sources)
        self._install(sim)

    def _rebuild(self, spec: SystemSpec) -> None:
        """Build ``spec`` and continue the run in it from the current tick."""
        self._adopt(self._carried(spec))

    def _stimuli(self) -> list[dict[str, Any]]:
        return [e for c in self.clamps.values() for e in c.entries]

    # --- Session ---------------------------------------------------------------------------

    @property
    def tick(self) -> int:
        """The next tick to run."""
        return self.sim.tick

    @property
    def time(self) -> float:
        """Seconds of simulated time run."""
        return self.sim.tick * self.spec.dt

    @property
    def episode(self) -> int:
        """The current episode."""
        return self.sim.episode

    @property
    def dt(self) -> float:
        """Seconds per tick."""
        return float(self.spec.dt)

    def system(self) -> dict[str, Any]:
        """Return ``/api/system``'s JSON."""
        return self._system

    def yaml(self) -> str:
        """Return the system with every change made (module ones included) as YAML."""
        return dump(self.edits.spec())

    def field_shapes(self) -> dict[str, list[int]]:
        """Group states and module recordables."""
        out = dict(self._groups)
        for pname, bm in self.built.modules.items():
            for key, arr in bm.module.recordables().items():
                out[f"modules/{pname}/{key}"] = list(np.shape(arr))
        return out

    def panel_names(self) -> list[str]:
        """Return the processes whose modules offer a panel."""
        return [p["name"] for p in self._panels]

    def status_extra(self) -> dict[str, Any]:
        """Episodes' outcomes, the recording, the clamps and the build's version."""
        return {"outcomes": [e[3] for e in list(self.sim.episodes)],
                "recording": None if self.record_path is None else str(self.record_path),
                "clamps": [c.as_json() for c in list(self.clamps.values())],
                "ticks": self.spec.run_ticks, "version": self.version}

    def _values(self, names: Iterable[str]) -> dict[str, np.ndarray]:
        out = {}
        for name in names:
            arr = self._arrays.get(name)
            if arr is None:
                _, pname, key = name.split("/", 2)
                bm = self.built.modules.get(pname)
                arr = None if bm is None else bm.module.recordables().get(key)
            if arr is not None:
                out[name] = np.array(arr, dtype=np.float32)
        return out

    def _panel_states(self, names: Iterable[str]) -> dict[str, Any]:
        return {n: self.built.modules[n].module.view_state() for n in names
                if n in self.built.modules}

    def _advance(self, n: int) -> int:
        planned = self.spec.run_ticks
        n = min(n, planned - self.sim.tick)
        before = self.sim.tick
        over = n > 0 and self.sim.run(n, self.recorder) == "episodes"
        if over or self.sim.tick >= planned:
            self._finish()
        return self.sim.tick - before

    def _finish(self) -> None:
        """End the run: close the open episode and the trace, as ``neurosim run`` does."""
        self.sim.finish()
        self.finished = True
        self.running = False
        self._stop_recording("complete")

    def _close(self) -> None:
        self._stop_recording("stopped")

    # --- commands --------------------------------------------------------------------------

    def _command(self, cmd: str, msg: Mapping[str, Any]) -> dict[str, Any]:
        handler = {"set": self._set, "clamp": self._clamp, "unclamp": self._unclamp,
                   "record": self._record, "reset": self._reset}.get(cmd)
        if handler is None:
            if cmd == "seek":
                raise CommandError("seek is for replays; a live run goes forward only")
            raise CommandError(f"unknown command '{cmd}' (commands: run, pause, step, reset, "
                               "speed, subscribe, set, clamp, unclamp, record, status)")
        try:
            return handler(msg)
        except ConfigError as exc:
            raise CommandError(str(exc)) from None

    def _reset(self, msg: Mapping[str, Any]) -> dict[str, Any]:
        spec = self.edits.spec()
        sim = Simulator(build(spec))
        self._stop_recording("stopped")
        self.clamps.clear()
        self.finished, self.running, self.error = False, False, None
        self._install(sim)
        self._set_running(False)
        return {}

    def _set(self, msg: Mapping[str, Any]) -> dict[str, Any]:
        path = msg.get("path")
        if not isinstance(path, str):
            raise CommandError("'path' must be a parameter path (/api/system lists them)")
        value = self.edits.propose(path, msg.get("value"))
        param = self.edits.params[path]
        if param.live:
            spec = self.edits.trial(path, value, True, self._stimuli())
            if any(not self.edits.params[p].live for p in self.edits.overrides):
                self.edits.trial(path, value, False)  # the whole edited system must hold too
            sim = self._carried(spec)
            self.edits.commit(path, value)
            self._adopt(sim)
        else:
            build(self.edits.trial(path, value, False))  # a module builds or it is refused
            self.edits.commit(path, value)
            self._describe()
        return {"live": param.live}

    def _clamp(self, msg: Mapping[str, Any]) -> dict[str, Any]:
        group = msg.get("group")
        g = self.built.groups.get(group) if isinstance(group, str) else None
        if g is None:
            raise CommandError(f"unknown group {group!r}")
        mode = msg.get("mode", "clamp")
        if mode not in MODES:
            raise CommandError(f"'mode' must be one of {', '.join(MODES)}")
        cells = self._cells(g.topology, msg.get("cells"))
        n = g.size if cells is None else len(cells)
        raw = msg.get("value", 1.0)
        try:
            value = np.asarray(raw, dtype=np.float64)
        except (TypeError, ValueError):
            raise CommandError("'value' must be a number or a list of numbers") from None
        if value.ndim > 1 or (value.ndim == 1 and value.size != n) or value.dtype.kind != "f":
            raise CommandError(f"'value' must be a number or a list of {n} numbers")
        if not np.isfinite(value).all():
            raise CommandError("'value' must be finite")
        ticks = msg.get("ticks")
        if ticks is not None and (not isinstance(ticks, int) or isinstance(ticks, bool)
                                  or ticks < 1):
            raise CommandError("'ticks' must be an integer >= 1 or null (until unclamp)")
        first = self.sim.tick
        last = None if ticks is None else first + ticks - 1
        entries = clamp_stimuli(g.size, g.name, mode, cells, value, first, last)
        self._rebuild(self.edits.spec(True, self._stimuli() + entries))
        k = self._next_clamp
        self._next_clamp += 1
        self.clamps[k] = Clamp(k, g.name, mode, value.tolist(), last, tuple(entries))
        return {"clamp_id": k}

    @staticmethod
    def _cells(topology: Any, cells: Any) -> np.ndarray | None:
        """Return the cell indices of ``[[x, y], ...]`` (0-based), or None for all cells."""
        if cells is None:
            return None
        try:
            xy = np.asarray(cells, dtype=np.int64)
        except (TypeError, ValueError):
            raise CommandError("'cells' must be a list of [x, y] pairs") from None
        if xy.ndim != 2 or xy.shape[1] != 2 or not len(xy):
            raise CommandError("'cells' must be a non-empty list of [x, y] pairs")
        idx = topology.index_of(xy[:, 0] + 1, xy[:, 1] + 1)
        if (idx < 0).any():
            x, y = xy[int(np.flatnonzero(idx < 0)[0])]
            raise CommandError(f"no cell at [{x}, {y}] (cells are 0-based [x, y])")
        return np.unique(idx)

    def _unclamp(self, msg: Mapping[str, Any]) -> dict[str, Any]:
        k = msg.get("clamp_id")
        if not isinstance(k, int) or k not in self.clamps:
            raise CommandError(f"no clamp {k!r} (clamps: {sorted(self.clamps)})")
        rest = [e for j, c in self.clamps.items() if j != k for e in c.entries]
        self._rebuild(self.edits.spec(True, rest))
        del self.clamps[k]
        return {}

    def _record(self, msg: Mapping[str, Any]) -> dict[str, Any]:
        on = msg.get("on")
        if not isinstance(on, bool):
            raise CommandError("'on' must be true or false")
        if not on:
            path = self.record_path
            self._stop_recording("stopped")
            return {"path": None if path is None else str(path)}
        if self.recorder is not None:
            raise CommandError(f"already recording to {self.record_path}")
        if self.finished:
            raise CommandError("the run is over; reset to record a new one")
        path = msg.get("path")
        if path is not None and not isinstance(path, str):
            raise CommandError("'path' must be a file name")
        if path is None:
            stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
            out = Path("traces") / f"{Path(self.file).stem}-view-{stamp}.h5"
        else:
            out = Path(path)
        if out.is_dir():
            raise CommandError(f"output is a directory: {out}")
        out.parent.mkdir(parents=True, exist_ok=True)
        rec = make_recorder(self.built, out)
        rec.open()
        self.recorder, self.record_path = rec, out
        return {"path": str(out)}

    def _stop_recording(self, status: str) -> None:
        rec = self.recorder
        if rec is None:
            return
        self.recorder = None
        self.record_path = None
        rec.close({"status": status, "ticks_run": self.sim.tick,
                   "episodes_run": len(self.sim.episodes)})
