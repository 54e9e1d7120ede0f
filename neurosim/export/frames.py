"""A trace as labelled arrays (xarray) and data frames (pandas): the ``xarray`` extra.

Behind :meth:`Trace.to_xarray <neurosim.trace.Trace.to_xarray>`,
:meth:`~neurosim.trace.Trace.events_frame` and :meth:`~neurosim.trace.Trace.episodes_frame`.

The dataset's variables, all read into memory (select ``ticks`` for a long trace):

* ``<group>`` (state ``act``) and ``<group>.<state>``: dims ``(time, <group>_cell)``, with the
  cells' lattice coordinates ``<group>_x``, ``<group>_y`` (1-based, IQR's row-major order)
  for a full rectangle;
* ``<module>.<key>``: per-tick module datasets, dims ``(time, <module>.<key>_1, ...)``;
* ``<module>.<key>`` of per-episode datasets: dims ``(run, ...)``, one row per episode.

Coordinates along ``time`` (seconds): ``tick`` and ``episode`` (the index of the episode the
row belongs to, -1 outside every complete one), so ``ds["motor"].sel(time=slice(10, 20))`` and
``ds.groupby("episode")`` work. A dataset attribute that is a list of as many strings as an
axis has cells (e.g. ``landmark_ids``) labels that axis.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd
    import xarray as xr

    from ..trace import Trace

__all__ = ["episode_of_ticks", "episodes_frame", "events_frame", "to_xarray"]

#: the fixed columns of :func:`events_frame` (a payload key of one of these names stays in
#: ``payload`` only)
EVENT_COLUMNS = ("tick", "time", "episode", "kind", "payload")


def episode_of_ticks(ticks: np.ndarray, episodes: list[dict[str, Any]]) -> np.ndarray:
    """Return the episode index of each tick (``start_tick <= tick <= end_tick``), else -1."""
    out = np.full(len(ticks), -1, dtype=np.int64)
    if not episodes:
        return out
    starts = np.array([e["start_tick"] for e in episodes])
    ends = np.array([e["end_tick"] for e in episodes])
    order = np.argsort(starts, kind="stable")
    k = np.searchsorted(starts[order], ticks, side="right") - 1
    inside = k >= 0
    j = order[np.clip(k, 0, None)]
    inside &= ticks <= ends[j]
    out[inside] = np.array([episodes[i]["index"] for i in j[inside]], dtype=np.int64)
    return out


def _labels(attrs: dict[str, Any], dims: tuple[str, ...],
            shape: tuple[int, ...]) -> dict[str, Any]:
    """Coordinates for the axes a string-list attribute of the same length names."""
    coords: dict[str, Any] = {}
    for _, value in sorted(attrs.items()):
        if not (isinstance(value, list) and value and all(isinstance(v, str) for v in value)):
            continue
        for dim, size in zip(dims[1:], shape[1:], strict=True):
            if size == len(value) and dim not in coords:
                coords[dim] = value
                break
    return coords


def _plain(attrs: dict[str, Any]) -> dict[str, Any]:
    """Attributes as netCDF accepts them (lists of numbers or strings kept, others as text)."""
    def flat(v: Any) -> bool:
        return isinstance(v, (str, int, float)) or (
            isinstance(v, list) and all(isinstance(x, (str, int, float)) for x in v))

    return {k: (v if flat(v) else str(v)) for k, v in attrs.items() if k != "row_index"}


def to_xarray(trace: Trace, ticks: slice | None = None) -> xr.Dataset:
    """Return the trace's groups and module datasets as one :class:`xarray.Dataset`.

    Parameters
    ----------
    trace : Trace
        The open trace.
    ticks : slice, optional
        Rows with ``start <= tick < stop`` (as :meth:`Trace.group`); per-episode datasets are
        whole.

    Returns
    -------
    xarray.Dataset
        See the module notes for the variables and coordinates.
    """
    import xarray as xr

    rows = trace._rows_for_ticks(ticks)
    sel = slice(None) if rows is None else rows
    tick = trace.ticks[sel]
    time = trace.time[sel]
    episodes = trace.episodes
    coords: dict[str, Any] = {
        "time": ("time", time, {"units": "s"}),
        "tick": ("time", tick),
        "episode": ("time", episode_of_ticks(tick, episodes)),
        "run": ("run", np.array([e["index"] for e in episodes], dtype=np.int64)),
    }
    data: dict[str, Any] = {}
    for g, states in sorted(trace.groups.items()):
        for state in sorted(states):
            attrs = trace.dataset_attrs(f"groups/{g}/{state}")
            values = trace.group(g, state, ticks)
            cell = f"{g}_cell"
            n = values.shape[1]
            coords[cell] = (cell, np.arange(n))
            w, h = (attrs.get("shape") or [n, 1])[:2]
            if w * h == n:
                coords[f"{g}_x"] = (cell, np.arange(n) % w + 1)
                coords[f"{g}_y"] = (cell, np.arange(n) // w + 1)
            name = g if state == "act" else f"{g}.{state}"
            data[name] = xr.Variable(("time", cell), values,
                                     {"units": "a.u.", **_plain(attrs)})
    for m, keys in sorted(trace.modules.items()):
        for key in sorted(keys):
            path = f"modules/{m}/{key}"
            attrs = trace.dataset_attrs(path)
            per_episode = attrs.get("row_index") == "/episodes"
            values = trace.module(m, key, ticks)
            name = f"{m}.{key}"
            dims = ("run" if per_episode else "time",
                    *(f"{name}_{i}" for i in range(1, values.ndim)))
            for dim, labels in _labels(attrs, dims, values.shape).items():
                coords[dim] = (dim, labels)
            data[name] = xr.Variable(dims, values, _plain(attrs))
    return xr.Dataset(data, coords=coords, attrs={k: v for k, v in _plain(trace.attrs).items()
                                                  if k != "system_yaml"})


def events_frame(trace: Trace, kind: str | None = None) -> pd.DataFrame:
    """Return the events as a :class:`pandas.DataFrame`, one row per event.

    Columns ``tick``, ``time`` (s), ``episode``, ``kind``, ``payload`` (the decoded mapping),
    then one column per payload key (NaN where an event lacks it); a key named like a fixed
    column is found in ``payload`` only.

    Parameters
    ----------
    trace : Trace
        The open trace.
    kind : str, optional
        Only events of this kind.
    """
    import pandas as pd

    events = trace.events(kind)
    dt = trace.dt
    rows = []
    for e in events:
        row: dict[str, Any] = {"tick": e["tick"], "time": e["tick"] * dt,
                               "episode": e["episode"], "kind": e["kind"],
                               "payload": e["payload"]}
        if isinstance(e["payload"], dict):
            row.update({k: v for k, v in e["payload"].items() if k not in EVENT_COLUMNS})
        rows.append(row)
    return pd.DataFrame(rows, columns=None if rows else list(EVENT_COLUMNS))


def episodes_frame(trace: Trace) -> pd.DataFrame:
    """Return the episodes as a :class:`pandas.DataFrame` indexed by ``episode``.

    Columns ``start_tick``, ``end_tick`` (inclusive), ``outcome``, ``start_time`` and
    ``stop_time`` (s; the episode is ``[start_time, stop_time)``), ``duration`` (s).
    """
    import pandas as pd

    dt = trace.dt
    frame = pd.DataFrame(trace.episodes, columns=["index", "start_tick", "end_tick", "outcome"])
    frame = frame.rename(columns={"index": "episode"}).set_index("episode")
    frame["start_time"] = frame["start_tick"] * dt
    frame["stop_time"] = (frame["end_tick"] + 1) * dt
    frame["duration"] = frame["stop_time"] - frame["start_time"]
    return frame
