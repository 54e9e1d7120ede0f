"""The NWB tables of an export: trials (the episodes), events by kind, named points.

Each builder takes the open :class:`~neurosim.trace.Trace` and the modules' hints and returns
pynwb objects; :mod:`neurosim.export.nwb` puts them in the file.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from hdmf.common import DynamicTable, VectorData
from pynwb import NWBFile
from pynwb.event import EventsTable, TimestampVectorData

from ..trace import Trace, _text
from .hints import ExportHints, PointsHint

__all__ = ["add_trials", "events_tables", "points_table"]

#: rows of /events read at once (a row holds a fixed-width payload field of about 2 KB)
EVENT_BLOCK_ROWS = 2048
#: an events table's own column names (a payload key of that name becomes payload_<key>)
_EVENT_COLUMNS = frozenset({"id", "timestamp", "duration", "tick", "episode", "payload"})


def _describe(attrs: dict[str, Any]) -> str:
    """Return the labelling attributes of a dataset (e.g. ``landmark_ids``) as text."""
    return "; ".join(f"{k}: {v}" for k, v in sorted(attrs.items()) if k != "row_index")


def add_trials(nwb: NWBFile, tr: Trace, hints: dict[str, ExportHints]) -> None:
    """Write the episodes as the trials table, with per-episode module data and hint columns.

    An episode runs from ``start_tick`` to ``end_tick`` inclusive, so a trial is the interval
    ``[start_tick * dt, (end_tick + 1) * dt)``. Every per-episode module dataset a hint does not
    claim becomes a column ``<module>_<key>``; each :class:`~neurosim.export.hints.TrialColumn`
    a column of its own name (prefixed with the module's name if two modules offer the same).
    """
    episodes = tr.episodes
    if not episodes:
        return
    dt = tr.dt
    columns: list[tuple[str, str, np.ndarray]] = [
        ("outcome", "how the episode ended, as its module reported it",
         np.array([e["outcome"] for e in episodes], dtype=object)),
        ("start_tick", "first tick of the episode", np.array([e["start_tick"] for e in episodes])),
        ("end_tick", "last tick of the episode (inclusive)",
         np.array([e["end_tick"] for e in episodes])),
    ]
    offered: dict[str, list[tuple[str, str, np.ndarray]]] = {}
    for module, keys in sorted(tr.modules.items()):
        hint = hints.get(module, ExportHints())
        claimed = hint.claimed()
        for key in sorted(keys):
            attrs = tr.dataset_attrs(f"modules/{module}/{key}")
            if attrs.get("row_index") != "/episodes" or key in claimed:
                continue
            unit = hint.units.get(key, "a.u.")
            text = hint.descriptions.get(key, f"per-episode dataset {key} of module {module}")
            labels = _describe(attrs)
            columns.append((f"{module}_{key}".replace("/", "_"),
                            f"{text} (unit: {unit}){'; ' + labels if labels else ''}",
                            tr.module(module, key)))
        for col in hint.trial_columns:
            offered.setdefault(col.name, []).append((module, col.description, col.values))
    for name, offers in offered.items():
        for module, text, values in offers:
            columns.append((name if len(offers) == 1 else f"{module}_{name}", text,
                            np.asarray(values)))
    starts = [e["start_tick"] * dt for e in episodes]
    stops = [(e["end_tick"] + 1) * dt for e in episodes]
    for name, text, _ in columns:
        nwb.add_trial_column(name=name, description=text)
    for i in range(len(episodes)):
        nwb.add_trial(start_time=starts[i], stop_time=stops[i],
                      **{name: values[i] for name, _, values in columns})


def _event_rows(tr: Trace) -> dict[str, list[tuple[int, int, str]]]:
    """Read ``/events`` a block at a time: ``(tick, episode, payload JSON)`` by kind."""
    out: dict[str, list[tuple[int, int, str]]] = {}
    if "events" not in tr._f:
        return out
    ds = tr._ds("events")
    for lo in range(0, ds.shape[0], EVENT_BLOCK_ROWS):
        for r in ds[lo:lo + EVENT_BLOCK_ROWS]:
            out.setdefault(_text(r["kind"]), []).append(
                (int(r["tick"]), int(r["episode"]), _text(r["payload"]) or "null"))
    return out


def _payload_column(values: list[Any]) -> tuple[np.ndarray, str] | None:
    """One payload key over a kind's rows as a typed column (``None``: JSON text instead).

    Numbers become float64 (NaN where a row lacks the key or holds null) or int64 when every
    row has an integer; booleans present in every row a bool column; strings a text column
    (empty where absent); lists of numbers of one length in every row a 2-D float column.
    Anything else (mappings, ragged lists, mixed types) is left to JSON text.
    """
    present = [v for v in values if v is not None]
    if not present:
        return None
    if all(isinstance(v, bool) for v in present):
        if len(present) == len(values):
            return np.array(values, dtype=bool), "bool"
        return None
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        if len(present) == len(values) and all(isinstance(v, int) for v in present):
            return np.array(values, dtype=np.int64), "int"
        return np.array([np.nan if v is None else float(v) for v in values]), "float"
    if all(isinstance(v, str) for v in present):
        return np.array(["" if v is None else v for v in values], dtype=object), "str"
    if len(present) == len(values) and all(_numbers(v) for v in present):
        if len({len(v) for v in present}) == 1:  # e.g. a position [x, y] in every row
            return np.array(values, dtype=float), "float array"
    return None


def _numbers(value: Any) -> bool:
    """Whether ``value`` is a non-empty list of numbers (not booleans)."""
    return isinstance(value, list) and bool(value) and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)


def events_tables(tr: Trace) -> list[EventsTable]:
    """One NWB events table per event kind, with the payload's keys as columns.

    Every table has ``timestamp`` (s), ``tick`` and ``episode``, and a column per payload key:
    typed where its values allow (see :func:`_payload_column`), else each row's value as JSON
    text. A key named like one of the table's own columns is written as ``payload_<key>``.
    """
    dt = tr.dt
    tables = []
    for kind, rows in sorted(_event_rows(tr).items()):
        payloads = [json.loads(p) for _, _, p in rows]
        keys = sorted({k for p in payloads if isinstance(p, dict) for k in p})
        cols = [
            TimestampVectorData(name="timestamp", description="time of the event's tick (s)",
                                data=np.array([t * dt for t, _, _ in rows]), resolution=dt),
            VectorData(name="tick", description="tick of the event",
                       data=np.array([t for t, _, _ in rows], dtype=np.int64)),
            VectorData(name="episode", description="episode index the event belongs to",
                       data=np.array([e for _, e, _ in rows], dtype=np.int64)),
        ]
        if any(not isinstance(p, dict) for p in payloads):  # a payload that is no mapping
            cols.append(VectorData(name="payload", description="the event's payload (JSON)",
                                   data=np.array([p for _, _, p in rows], dtype=object)))
        for key in keys:
            values = [p.get(key) if isinstance(p, dict) else None for p in payloads]
            typed = _payload_column(values)
            if typed is None:  # lists, mappings, mixed types: each row's value as JSON text
                typed = np.array([json.dumps(v) for v in values], dtype=object), "JSON text"
            data, kind_of = typed
            name = f"payload_{key}" if key in _EVENT_COLUMNS else key
            absent = ", NaN where absent" if kind_of == "float" else ""
            cols.append(VectorData(name=name, data=data,
                                   description=f"payload key {key!r} ({kind_of}{absent})"))
        tables.append(EventsTable(name=kind, columns=cols,
                                  description=f"the {kind!r} events the modules emitted",
                                  source_description="neurosim module events (/events)"))
    return tables


def points_table(hint: PointsHint, module: str) -> DynamicTable:
    """Return a :class:`~neurosim.export.hints.PointsHint` as a table: a row per point.

    Per-episode points give the columns ``episode``, ``label``, ``x``, ``y`` (NaN where the
    point is absent in that episode); fixed points ``label``, ``x``, ``y`` and ``radius``.
    """
    unit = f"{hint.unit}, {hint.reference_frame}"
    pos = np.asarray(hint.positions, dtype=float)
    if hint.per_episode:
        n_ep, n_pt = pos.shape[:2]
        data: dict[str, tuple[str, np.ndarray]] = {
            "episode": ("episode index", np.repeat(np.arange(n_ep), n_pt)),
            "label": ("point label", np.array(list(hint.labels) * n_ep, dtype=object)),
            "x": (f"x ({unit}); NaN: absent in the episode", pos[..., 0].reshape(-1)),
            "y": (f"y ({unit}); NaN: absent in the episode", pos[..., 1].reshape(-1)),
        }
    else:
        data = {
            "label": ("point label", np.array(hint.labels, dtype=object)),
            "x": (f"x ({unit})", pos[:, 0]),
            "y": (f"y ({unit})", pos[:, 1]),
        }
    if hint.radii is not None:
        radii = np.asarray(hint.radii, dtype=float)
        data["radius"] = (f"radius of the point's disc ({hint.unit})",
                          np.tile(radii, pos.shape[0]) if hint.per_episode else radii)
    cols = [VectorData(name=k, description=d, data=v) for k, (d, v) in data.items()]
    return DynamicTable(name=hint.name, columns=cols,
                        description=f"{hint.description} (module {module}; {unit})")
