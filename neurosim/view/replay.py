"""A finished trace played back to the page: seek, play and speed, no simulation.

The page gets the same description (built from the trace's ``system_yaml``, never run), the
fields are the trace's per-tick datasets and the panels' states come from the modules'
recorded datasets (``Module.view_replay``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..build import Built, build
from ..errors import ConfigError, Location
from ..spec import loads
from ..trace import Trace
from .session import CommandError, Session
from .system import describe, panels

__all__ = ["ReplaySession"]


class ReplaySession(Session):
    """A trace for the page.

    Parameters
    ----------
    path : str or Path
        The trace file.

    Raises
    ------
    ConfigError
        When it is not a readable trace, holds no rows, or its system cannot be rebuilt.
    """

    mode = "replay"

    def __init__(self, path: str | Path) -> None:
        super().__init__()
        self.path = Path(path)
        with Trace(self.path) as tr:
            self._ticks = tr.ticks
            self._dt = tr.dt
            text = tr.system_yaml
            attrs = tr.attrs
            self._fields, self._sets = self._datasets(tr)
            self._episodes = tr.episodes
        where = Location(str(self.path))
        if not len(self._ticks):
            raise ConfigError("the trace holds no recorded ticks", where)
        if text is None:
            raise ConfigError("the trace has no system_yaml to show", where)
        try:
            self.built: Built = build(loads(text, str(self.path)), int(attrs.get("seed", 0)),
                                      backend="numpy")
        except ConfigError as exc:
            raise ConfigError(f"cannot rebuild the trace's system: {exc}", where) from None
        self._yaml = text
        self._file = h5py.File(self.path, "r", swmr=True)
        self.row = 0
        self.ticks_per_s = 1.0 / self._dt  # real time
        self._panels = panels(self.built)
        self._system = describe(self.built, str(self.path), self.mode,
                                int(self._ticks[-1]) + 1, int(attrs.get("record_every", 1)),
                                self._fields, [], self._panels)

    @staticmethod
    def _datasets(tr: Trace) -> tuple[dict[str, list[int]], dict[str, str]]:
        """Return the per-tick datasets as fields (with shapes) and their HDF5 paths."""
        fields: dict[str, list[int]] = {}
        sets: dict[str, str] = {}
        for g, states in tr.groups.items():
            for s, shape in states.items():
                name = f"groups/{g}/{s}"
                attrs = tr.dataset_attrs(name)
                fields[name] = list(attrs.get("shape", [int(np.prod(shape[1:])), 1]))
                sets[name] = name
        for m, keys in tr.modules.items():
            for k, shape in keys.items():
                name = f"modules/{m}/{k}"
                if tr.dataset_attrs(name).get("row_index") == "/episodes":
                    continue
                fields[name] = list(shape[1:])
                sets[name] = name
        return fields, sets

    # --- Session ---------------------------------------------------------------------------

    @property
    def tick(self) -> int:
        """The tick of the row shown."""
        return int(self._ticks[self.row])

    @property
    def time(self) -> float:
        """Seconds at the row shown."""
        return self.tick * self._dt

    @property
    def episode(self) -> int:
        """The episode the row shown belongs to."""
        t = self.tick
        return sum(1 for e in self._episodes if e["end_tick"] < t)

    @property
    def dt(self) -> float:
        """Seconds per tick."""
        return self._dt

    def system(self) -> dict[str, Any]:
        """Return ``/api/system``'s JSON."""
        return self._system

    def yaml(self) -> str:
        """Return the trace's system YAML."""
        return self._yaml

    def field_shapes(self) -> dict[str, list[int]]:
        """Return the trace's per-tick datasets."""
        return self._fields

    def panel_names(self) -> list[str]:
        """Return the processes whose modules offer a panel."""
        return [p["name"] for p in self._panels]

    def status_extra(self) -> dict[str, Any]:
        """Outcomes of the episodes over by the row shown, and the trace's rows."""
        t = self.tick
        return {"outcomes": [e["outcome"] for e in self._episodes if e["end_tick"] < t],
                "recording": None, "clamps": [], "rows": len(self._ticks), "row": self.row,
                "ticks": int(self._ticks[-1]) + 1, "version": 1}

    def _values(self, names: Iterable[str]) -> dict[str, np.ndarray]:
        return {n: np.asarray(self._file[self._sets[n]][self.row], dtype=np.float32)
                for n in names if n in self._sets}

    def _panel_states(self, names: Iterable[str]) -> dict[str, Any]:
        out = {}
        for n in names:
            bm = self.built.modules.get(n)
            if bm is None:
                continue
            prefix = f"modules/{n}/"
            rows = {k[len(prefix):]: self._file[v][self.row] for k, v in self._sets.items()
                    if k.startswith(prefix)}
            out[n] = bm.module.view_replay(rows)
        return out

    def _advance(self, n: int) -> int:
        """Move on to the first row ``n`` ticks or more ahead."""
        before = self.tick
        last = len(self._ticks) - 1
        self.row = min(last, max(self.row + 1,
                                 int(np.searchsorted(self._ticks, before + n, "left"))))
        if self.row >= last:
            self.finished, self.running = True, False
        return self.tick - before

    def _step(self, n: int) -> int:
        """Step ``n`` recorded rows."""
        before = self.tick
        last = len(self._ticks) - 1
        self.row = min(last, self.row + n)
        self.finished = self.row >= last
        return self.tick - before

    def _command(self, cmd: str, msg: Mapping[str, Any]) -> dict[str, Any]:
        if cmd == "seek":
            tick = msg.get("tick")
            if not isinstance(tick, int) or isinstance(tick, bool):
                raise CommandError("'tick' must be an integer")
            self._set_running(False)
            self.row = min(len(self._ticks) - 1, int(np.searchsorted(self._ticks, tick, "left")))
            self.finished = self.row >= len(self._ticks) - 1
            return {"tick": self.tick}
        if cmd == "reset":
            return self._command("seek", {"tick": 0})
        if cmd in ("set", "clamp", "unclamp", "record"):
            raise CommandError(f"'{cmd}' needs a live run; this is a replay of {self.path}")
        raise CommandError(f"unknown command '{cmd}' (commands: run, pause, step, reset, speed, "
                           "subscribe, seek, status)")

    def _close(self) -> None:
        self._file.close()
