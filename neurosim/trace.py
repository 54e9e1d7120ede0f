"""Reading traces: the :class:`Trace` API behind ``neurosim inspect`` and ``neurosim plot``.

A trace is read in SWMR-read mode, so the same code reads a finished file and a file the
simulator is still writing (every property re-reads the current length). The file of a killed
run, which ordinary ``h5py.File(path)`` and other HDF5 tools refuse to open, is repaired first
with a one-line notice (:mod:`neurosim.record.repair`; where it cannot be, it is read as it is).

The number of complete rows is ``len(/ticks)``: the recorder extends ``/ticks`` last at every
flush (see :mod:`neurosim.record`), so every series is read up to that length. Per-episode
series are read up to ``len(/episodes)`` in the same way.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING, Any

import h5py
import numpy as np

from .errors import ConfigError, Location
from .record.repair import repair_notice, superblock_offset

__all__ = ["Trace"]

#: a dataset's shape as listed: (complete rows, *row shape)
Shape = tuple[int, ...]
# Attributes HDF5 itself manages (dimension scales); never shown as user metadata.
_INTERNAL_ATTRS = frozenset(
    {"CLASS", "NAME", "DIMENSION_LIST", "REFERENCE_LIST", "DIMENSION_LABELS"}
)


def _py(value: Any) -> Any:
    """Attribute value as plain Python (str, int, float, bool, list)."""
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return [_py(v) for v in value.tolist()] if value.dtype.kind in "OS" else value.tolist()
    return value


def _text(value: bytes | str) -> str:
    return value.decode("utf-8", errors="replace") if isinstance(value, bytes) else str(value)


if TYPE_CHECKING:  # pragma: no cover  (the xarray extra)
    import pandas as pd
    import xarray as xr


class Trace:
    """Read-only view of a neurosim HDF5 trace.

    Parameters
    ----------
    path : str or Path
        The trace file.

    Raises
    ------
    neurosim.errors.ConfigError
        If the file is missing, is not HDF5, cannot be opened or is not a neurosim trace.

    Notes
    -----
    Use as a context manager (``with Trace("run.h5") as tr: ...``) or call :meth:`close`.
    Arrays are returned as fresh numpy arrays; group states are ``(T, N)`` float32 with time
    first. Reshape a row with the ``shape`` attribute (``tr.dataset_attrs(...)["shape"]``) for
    space plots.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        where = Location(str(self.path))
        if not self.path.exists():
            raise ConfigError("no such trace file", where)
        if not self.path.is_file():
            raise ConfigError("not a file (expected an HDF5 trace)", where)
        if superblock_offset(self.path) is None:
            raise ConfigError("not an HDF5 file (expected a neurosim trace)", where)
        repair_notice(self.path)
        try:
            # swmr=True opens a file still being written (and a killed run's that could not be
            # repaired); it is harmless for ordinary files.
            self._f = h5py.File(self.path, "r", swmr=True)
        except OSError as e:
            raise ConfigError(f"cannot open trace: {e}", where) from e
        if not isinstance(self._f.get("ticks"), h5py.Dataset):
            self._f.close()
            raise ConfigError("not a neurosim trace (it has no /ticks dataset)", where)

    # -- life cycle ---------------------------------------------------------------------------

    def __enter__(self) -> Trace:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        """Close the file (idempotent)."""
        if self._f:
            self._f.close()

    def __repr__(self) -> str:
        return f"Trace({str(self.path)!r}, ticks={len(self)})"

    # -- low level ----------------------------------------------------------------------------

    def _ds(self, path: str) -> h5py.Dataset:
        ds = self._f[path]
        ds.refresh()  # see rows appended by a live writer since the last read
        return ds

    def __len__(self) -> int:
        """Return the number of complete recorded rows."""
        return int(self._ds("ticks").shape[0])

    @property
    def n_episodes(self) -> int:
        """Number of complete episode rows."""
        return int(self._ds("episodes").shape[0]) if "episodes" in self._f else 0

    def _rows_of(self, ds: h5py.Dataset) -> int:
        index = _py(ds.attrs.get("row_index", "/ticks"))
        return self.n_episodes if index == "/episodes" else len(self)

    def _read(self, path: str, rows: slice | None = None) -> np.ndarray:
        ds = self._ds(path)
        n = min(self._rows_of(ds), ds.shape[0])
        sel = slice(0, n) if rows is None else slice(*rows.indices(n))
        return ds[sel]

    def _rows_for_ticks(self, ticks: slice | None) -> slice | None:
        """Row slice selecting ``ticks.start <= tick < ticks.stop``; ``step`` thins rows."""
        if ticks is None:
            return None
        if not isinstance(ticks, slice):
            raise TypeError("ticks must be a slice of tick numbers, e.g. slice(100, 200)")
        if ticks.step is not None and ticks.step < 1:
            raise ValueError("ticks.step must be a positive number of rows")
        t = self.ticks
        lo = 0 if ticks.start is None else int(np.searchsorted(t, ticks.start, "left"))
        hi = len(t) if ticks.stop is None else int(np.searchsorted(t, ticks.stop, "left"))
        return slice(lo, max(lo, hi), ticks.step)

    def _tree(self, top: str) -> dict[str, dict[str, Shape]]:
        out: dict[str, dict[str, Shape]] = {}
        if top not in self._f:
            return out
        for name, grp in self._f[top].items():
            entries: dict[str, Shape] = {}

            def visit(key: str, obj: Any, entries: dict[str, Shape] = entries) -> None:
                if isinstance(obj, h5py.Dataset):
                    obj.refresh()
                    n = min(self._rows_of(obj), obj.shape[0])
                    entries[key] = (n, *obj.shape[1:])

            if isinstance(grp, h5py.Group):
                grp.visititems(visit)
                out[name] = entries
        return out

    # -- metadata -----------------------------------------------------------------------------

    @property
    def attrs(self) -> dict[str, Any]:
        """Root attributes as plain Python values."""
        return {k: _py(v) for k, v in self._f.attrs.items() if k not in _INTERNAL_ATTRS}

    def dataset_attrs(self, path: str) -> dict[str, Any]:
        """Attributes of any dataset or group, e.g. ``"groups/prox/act"``."""
        if path.strip("/") not in self._f:
            raise ConfigError(f"no {path!r} in the trace", Location(str(self.path)))
        obj = self._f[path.strip("/")]
        return {k: _py(v) for k, v in obj.attrs.items() if k not in _INTERNAL_ATTRS}

    @property
    def system_yaml(self) -> str | None:
        """The resolved system YAML stored at the start of the run (``None`` if absent)."""
        value = self._f.attrs.get("system_yaml")
        return None if value is None else _text(value)

    @property
    def dt(self) -> float:
        """Seconds per tick."""
        return float(self._f.attrs.get("dt", np.nan))

    # -- time ---------------------------------------------------------------------------------

    @property
    def ticks(self) -> np.ndarray:
        """Tick of every complete row, ``(T,)`` int64."""
        return self._ds("ticks")[:]

    @property
    def time(self) -> np.ndarray:
        """Time of every complete row in seconds, ``(T,)`` float64."""
        return self._read("time")

    # -- data ---------------------------------------------------------------------------------

    @property
    def groups(self) -> dict[str, dict[str, Shape]]:
        """Recorded groups: ``{group: {state: (T, N)}}``."""
        return self._tree("groups")

    @property
    def modules(self) -> dict[str, dict[str, Shape]]:
        """Module datasets: ``{module: {key: shape}}`` (keys may contain ``/``)."""
        return self._tree("modules")

    def _missing(self, what: str, name: str, choices: list[str]) -> ConfigError:
        listed = ", ".join(sorted(choices)) or "none"
        return ConfigError(
            f"no {what} {name!r} in the trace (recorded: {listed})", Location(str(self.path))
        )

    def _dataset(self, top: str, name: str, key: str, what: str, part: str) -> str:
        """Return the path ``top/name/key`` of a dataset, or raise the error listing what is.

        Only the one path is looked up; the whole tree (:meth:`_tree`, which refreshes every
        dataset) is walked for the error message alone.
        """
        path = f"{top}/{name}/{key}"
        ds = self._f.get(path) if "/" not in name else None
        # h5py normalises "a//b" and "a/b/"; only the listed spelling counts as found
        if isinstance(ds, h5py.Dataset) and ds.name == "/" + path:
            return path
        tree = self._tree(top)
        if name not in tree:
            raise self._missing(what, name, list(tree))
        raise self._missing(f"{part} of {what} {name!r}:", key, list(tree[name]))

    def group(self, name: str, state: str = "act", ticks: slice | None = None) -> np.ndarray:
        """One recorded group state, ``(T, N)``.

        Parameters
        ----------
        name : str
            Group name.
        state : str
            State name (``act``, ``vm`` ...).
        ticks : slice, optional
            Rows with ``start <= tick < stop`` (tick numbers, not row numbers); ``step``
            keeps every step-th of those rows.
        """
        path = self._dataset("groups", name, state, "group", "state")
        return self._read(path, self._rows_for_ticks(ticks))

    def module(self, name: str, key: str, ticks: slice | None = None) -> np.ndarray:
        """One module dataset, e.g. ``module("arena", "pose")`` → ``(T, 3)``.

        Per-episode datasets (e.g. landmark positions) have one row per episode; ``ticks``
        applies to per-tick datasets only.
        """
        path = self._dataset("modules", name, key, "module", "dataset")
        per_episode = _py(self._f[path].attrs.get("row_index")) == "/episodes"
        rows = None if per_episode else self._rows_for_ticks(ticks)
        return self._read(path, rows)

    @property
    def episodes(self) -> list[dict[str, Any]]:
        """Complete episodes: ``[{index, start_tick, end_tick, outcome}, ...]``."""
        if "episodes" not in self._f:
            return []
        table = self._ds("episodes")[:]
        return [
            {
                "index": int(r["index"]),
                "start_tick": int(r["start_tick"]),
                "end_tick": int(r["end_tick"]),
                "outcome": _text(r["outcome"]),
            }
            for r in table
        ]

    def events(self, kind: str | None = None) -> list[dict[str, Any]]:
        """Events ``[{tick, episode, kind, payload}, ...]``, payload decoded from JSON.

        Parameters
        ----------
        kind : str, optional
            Only events of this kind.
        """
        if "events" not in self._f:
            return []
        out: list[dict[str, Any]] = []
        for r in self._ds("events")[:]:
            k = _text(r["kind"])
            if kind is not None and k != kind:
                continue
            out.append(
                {
                    "tick": int(r["tick"]),
                    "episode": int(r["episode"]),
                    "kind": k,
                    "payload": json.loads(_text(r["payload"]) or "null"),
                }
            )
        return out

    # -- summary ------------------------------------------------------------------------------

    def summary(self) -> str:
        """Describe what is in the trace (the text ``neurosim inspect`` prints)."""
        attrs = self.attrs
        lines = [f"trace: {self.path}"]
        lines.append(
            f"system: {attrs.get('system_name', '?')}   seed: {attrs.get('seed', '?')}   "
            f"dt: {attrs.get('dt', '?')} s"
        )
        ticks = self.ticks
        if len(ticks):
            t = ticks * self.dt
            lines.append(
                f"ticks: {len(ticks)} recorded, {ticks[0]}..{ticks[-1]} ({t[0]:.3f}-{t[-1]:.3f} s)"
            )
        else:
            lines.append("ticks: 0 recorded")
        status = attrs.get("status")
        if status is None:
            lines.append("status: not closed (still running, or the run was killed)")
        else:
            lines.append(f"status: {status}")

        groups = self.groups
        lines.append(f"groups ({len(groups)}):")
        width = max([len(g) for g in groups] + [1])
        for g in sorted(groups):
            states = ", ".join(f"{s} {_shape(sh)}" for s, sh in sorted(groups[g].items()))
            extra = ""
            if groups[g]:
                first = sorted(groups[g])[0]
                a = self.dataset_attrs(f"groups/{g}/{first}")
                bits = [f"shape {a['shape']}"] if "shape" in a else []
                bits += [str(a["neuron_type"])] if "neuron_type" in a else []
                extra = ("   " + "  ".join(bits)) if bits else ""
            lines.append(f"  {g:<{width}}  {states}{extra}")

        modules = self.modules
        lines.append(f"modules ({len(modules)}):")
        width = max([len(m) for m in modules] + [1])
        for m in sorted(modules):
            parts = []
            for key, sh in sorted(modules[m].items()):
                per = self._f[f"modules/{m}/{key}"].attrs.get("row_index")
                suffix = " per episode" if _py(per) == "/episodes" else ""
                parts.append(f"{key} {_shape(sh)}{suffix}")
            lines.append(f"  {m:<{width}}  {', '.join(parts) or '(attributes only)'}")

        episodes = self.episodes
        outcomes = Counter(e["outcome"] for e in episodes)
        detail = ", ".join(f"{k} {v}" for k, v in sorted(outcomes.items()))
        lines.append(f"episodes: {len(episodes)}" + (f" ({detail})" if detail else ""))
        events = self.events()
        kinds = Counter(e["kind"] for e in events)
        detail = ", ".join(f"{k} {v}" for k, v in sorted(kinds.items()))
        lines.append(f"events: {len(events)}" + (f" ({detail})" if detail else ""))

        lines.append("attrs:")
        for key in sorted(attrs):
            lines.append(f"  {key}: {_short(attrs[key])}")
        return "\n".join(lines)

    # -- analysis (the xarray extra: neurosim.export.frames) -----------------------------------

    def to_xarray(self, ticks: slice | None = None) -> xr.Dataset:
        """Return groups and module datasets as labelled arrays (see :mod:`neurosim.export.frames`).

        ``tr.to_xarray()["motor"].sel(time=slice(10, 20))``; ``.groupby("episode")``.
        """
        from .export.frames import to_xarray

        return to_xarray(self, ticks)

    def events_frame(self, kind: str | None = None) -> pd.DataFrame:
        """Return the events as a data frame (:func:`neurosim.export.frames.events_frame`)."""
        from .export.frames import events_frame

        return events_frame(self, kind)

    def episodes_frame(self) -> pd.DataFrame:
        """Return the episodes as a data frame (:func:`neurosim.export.frames.episodes_frame`)."""
        from .export.frames import episodes_frame

        return episodes_frame(self)


def _shape(shape: Shape) -> str:
    return "(" + ", ".join(str(s) for s in shape) + ")"


def _short(value: Any, limit: int = 72) -> str:
    text = str(value)
    if "\n" in text or len(text) > limit:
        n_lines = text.count("\n") + 1
        return f"<{len(text)} chars, {n_lines} lines>"
    return text
