"""A trace as an NWB file (``neurosim export TRACE.h5 --format nwb``).

Where each part of the trace goes:

===========================  ===============================================================
trace                        NWB file
===========================  ===============================================================
root attrs                   ``session_description``, ``identifier`` (system, seed, created),
                             ``session_start_time`` (``created``), ``source_script`` (the
                             resolved system YAML), ``was_generated_by`` (neurosim version),
                             ``notes`` (how to regenerate the run)
``/episodes``                the ``trials`` table (``outcome``, ticks, per-episode module data,
                             the modules' trial columns)
``/groups/<g>/<state>``      ``processing/groups``: a ``TimeSeries`` ``<g>_<state>``, unit
                             ``a.u.``, lattice shape and neuron type in the description
``/connections/<c>/<state>`` ``processing/connections``: a ``TimeSeries`` ``<c>_<state>``
``/modules/<m>/<key>``       ``processing/behavior`` for what a module's hints name as
                             positions (``Position``), headings (``CompassDirection``) and
                             points (tables); every other per-tick dataset a ``TimeSeries``
                             ``<m>_<key>`` in ``processing/modules``
``/events``                  one events table per kind (``events/<kind>``) with its payloads
===========================  ===============================================================

The per-tick series are streamed: each is copied through a buffer of ``buffer_mb`` (see
:class:`~neurosim.export.chunks.DatasetRows`), so the memory of an export does not grow with the
run's length. Series share one clock: a start time and rate when the ticks are evenly spaced,
else the timestamps of the first series, linked by the others.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from hdmf.backends.hdf5 import H5DataIO
from pynwb import NWBHDF5IO, NWBFile, ProcessingModule, TimeSeries
from pynwb.behavior import CompassDirection, Position, SpatialSeries
from pynwb.file import Subject

from .. import __version__
from ..errors import ConfigError, Location
from ..trace import Trace
from .chunks import DatasetRows, clock
from .hints import ExportHints, module_hints
from .nwb_tables import _describe, add_trials, events_tables, points_table

__all__ = ["export_nwb"]


def _start_time(tr: Trace) -> _dt.datetime:
    """Return the run's creation time (timezone-aware), or the file's modification time."""
    created = tr.attrs.get("created")
    if isinstance(created, str):
        try:
            when = _dt.datetime.fromisoformat(created)
        except ValueError:
            when = None
        if when is not None:
            return when if when.tzinfo else when.replace(tzinfo=_dt.timezone.utc)
    return _dt.datetime.fromtimestamp(tr.path.stat().st_mtime, _dt.timezone.utc)


def _file(tr: Trace) -> NWBFile:
    """Return the NWB file with the run's metadata: what ran, its seed, neurosim's version."""
    a = tr.attrs
    name, seed = a.get("system_name", tr.path.stem), a.get("seed", "?")
    version = a.get("neurosim_version", "unknown")
    start = _start_time(tr)
    yaml_text = tr.system_yaml
    return NWBFile(
        session_description=(f"neurosim simulation of system {name!r}, seed {seed}: "
                             f"{len(tr)} recorded ticks of {tr.dt} s, {tr.n_episodes} episodes"),
        identifier=f"neurosim:{name}:seed{seed}:{start.isoformat()}",
        session_start_time=start,
        session_id=f"{name}-seed{seed}",
        experiment_description=(f"a neurosim run of the system {name!r} (its YAML is the "
                                f"source_script), seed {seed}"),
        source_script=yaml_text or "(the trace holds no system YAML)",
        source_script_file_name=f"{name}.yaml",
        was_generated_by=[["neurosim", str(version)], ["neurosim export", __version__]],
        notes=(f"Simulated with neurosim {version} (backend {a.get('backend', '?')}, "
               f"record every {a.get('record_every', 1)} tick(s), status "
               f"{a.get('status', 'not closed')}). Regenerate: save source_script as "
               f"{name}.yaml and run `neurosim run {name}.yaml --seed {seed}`."),
        data_collection=(f"dt = {tr.dt} s per tick; rate-coded activity in arbitrary units; "
                         f"exported from {tr.path.name}"),
        keywords=["neurosim", "simulation", str(name)],
        # NWB files describe a subject; here it is the simulated agent, which exists from the
        # run's start (no species: it is no animal)
        subject=Subject(subject_id=f"{name}-seed{seed}", sex="U", date_of_birth=start,
                        description=f"simulated agent: the neurosim system {name!r}, seed {seed}"),
    )


class _Series:
    """Makes the per-tick series of one file, all on the trace's one clock."""

    def __init__(self, tr: Trace, buffer_mb: float) -> None:
        self.tr = tr
        self.n = len(tr)
        self.buffer_mb = buffer_mb
        self.timing = clock(tr._ds("ticks"), self.n, tr.dt)
        self._first: TimeSeries | None = None  # holds the timestamps the others link to

    def data(self, path: str, columns: int | tuple[int, ...] | None = None) -> Any:
        """Return the first ``n`` rows of dataset ``path``, streamed and gzip-compressed."""
        if self.n == 0:  # nothing to stream (a run that recorded no tick)
            shape = self.tr._f[path].shape[1:]
            if isinstance(columns, int):
                shape = ()
            elif columns is not None:
                shape = (len(columns),)
            return np.zeros((0, *shape), dtype=self.tr._f[path].dtype)
        return H5DataIO(DatasetRows(self.tr._f, path, self.n, columns,
                                    buffer_mb=self.buffer_mb), compression="gzip")

    def make(self, cls: Callable[..., TimeSeries], **kw: Any) -> TimeSeries:
        """Return a ``cls`` (``TimeSeries`` or ``SpatialSeries``) of ``kw`` on the clock."""
        if self.timing is not None:
            return cls(**kw, **self.timing)
        if self._first is None:
            times = self.data("time")
            self._first = cls(**kw, timestamps=times)
            return self._first
        return cls(**kw, timestamps=self._first)


def _states(nwb: NWBFile, series: _Series, top: str, description: str) -> None:
    """Each dataset of ``/<top>/<name>/<state>`` as a TimeSeries in ``processing/<top>``."""
    tree = {name: states for name, states in series.tr._tree(top).items() if states}
    if not tree:  # e.g. /connections holds only the static connectivity attributes
        return
    pm = nwb.create_processing_module(name=top, description=description)
    for name in sorted(tree):
        for state in sorted(tree[name]):
            path = f"{top}/{name}/{state}"
            attrs = series.tr.dataset_attrs(path)
            if top == "groups":
                text = (f"state {state!r} of group {name!r}: lattice shape (width, height) "
                        f"{attrs.get('shape')}, neuron type {attrs.get('neuron_type')}; "
                        f"cell index = (y - 1) * width + x - 1")
            else:
                text = (f"state {state!r} of connection {name!r}: synapse type "
                        f"{attrs.get('synapse_type')}, {attrs.get('source')} -> "
                        f"{attrs.get('target')}, one column per synapse")
            pm.add(series.make(TimeSeries, name=f"{name}_{state}".replace("/", "_"),
                               data=series.data(path), unit="a.u.", description=text))


def _modules(nwb: NWBFile, series: _Series, hints: dict[str, ExportHints]) -> None:
    """Write module datasets: behaviour where hints name it, TimeSeries otherwise."""
    tr = series.tr
    behavior: ProcessingModule | None = None
    position, compass = Position(name="Position"), CompassDirection(name="CompassDirection")
    generic: list[TimeSeries] = []
    for module, keys in sorted(tr.modules.items()):
        hint = hints.get(module, ExportHints())
        where = f"modules/{module}"
        for p in hint.positions:
            position.add_spatial_series(series.make(
                SpatialSeries, name=f"{module}_{p.name}", data=series.data(f"{where}/{p.key}",
                                                                            p.columns),
                reference_frame=p.reference_frame, unit=p.unit, description=p.description))
        for h in hint.headings:
            compass.add_spatial_series(series.make(
                SpatialSeries, name=f"{module}_{h.name}", data=series.data(f"{where}/{h.key}",
                                                                            h.column),
                reference_frame=h.reference_frame, unit=h.unit, description=h.description))
        claimed = hint.claimed()
        for key in sorted(keys):
            attrs = tr.dataset_attrs(f"{where}/{key}")
            if attrs.get("row_index") == "/episodes" or key in claimed:
                continue  # per-episode data goes to the trials table
            labels = _describe(attrs)
            text = hint.descriptions.get(key, f"dataset {key!r} of module {module!r}")
            generic.append(series.make(
                TimeSeries, name=f"{module}_{key}".replace("/", "_"),
                data=series.data(f"{where}/{key}"), unit=hint.units.get(key, "a.u."),
                description=text + (f"; {labels}" if labels else "")))
        tables = [points_table(pt, module) for pt in hint.points]
        if tables or hint.positions or hint.headings:
            if behavior is None:
                behavior = nwb.create_processing_module(
                    name="behavior", description="the simulated body: pose, heading, sites")
            for table in tables:
                behavior.add(table)
    if behavior is not None:
        for container in (position, compass):
            if container.spatial_series:
                behavior.add(container)
    if generic:
        pm = nwb.create_processing_module(
            name="modules", description="per-tick datasets the external modules recorded")
        for ts in generic:
            pm.add(ts)


def export_nwb(trace: str | Path, out: str | Path | None = None, *,
               buffer_mb: float = 16.0) -> Path:
    """Write a trace as an NWB file (the Python face of ``neurosim export --format nwb``).

    Parameters
    ----------
    trace : str or Path
        The neurosim trace.
    out : str or Path, optional
        The NWB file (default: the trace's path with suffix ``.nwb``). It is overwritten.
    buffer_mb : float
        Largest block of one dataset held in memory while it is copied.

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    neurosim.errors.ConfigError
        If the trace cannot be read or the output is the trace itself.
    """
    src = Path(trace)
    dest = Path(out) if out is not None else src.with_suffix(".nwb")
    if dest.exists() and dest.resolve() == src.resolve():
        raise ConfigError("the NWB file would overwrite the trace; give -o", Location(str(dest)))
    with Trace(src) as tr:
        hints = module_hints(tr)
        nwb = _file(tr)
        series = _Series(tr, buffer_mb)
        add_trials(nwb, tr, hints)
        _states(nwb, series, "groups",
                "rate-coded activity of the recorded neuron groups (arbitrary units)")
        _states(nwb, series, "connections", "recorded synapse states of the connections")
        _modules(nwb, series, hints)
        tables = events_tables(tr)
        if tables:
            nwb.add_events_table(tables)
        dest.parent.mkdir(parents=True, exist_ok=True)
        with NWBHDF5IO(str(dest), "w") as io:
            io.write(nwb)
    return dest
