"""Running a system end to end: build, record to HDF5 while it runs, close cleanly."""

from __future__ import annotations

import datetime as _dt
from collections.abc import Callable
from pathlib import Path
from typing import Any

from . import __version__
from .build import Built, build
from .record import EpisodeSeries, Recorder, Series
from .record.tracefile import check_output
from .simulator import Simulator
from .spec.load import dump
from .spec.schema import SystemSpec


def make_recorder(built: Built, path: str | Path) -> Recorder:
    """Return a recorder for everything the spec's ``record:`` asks for.

    The file is not touched yet.
    """
    spec = built.spec
    rec = spec.record
    series: list[Series] = []
    for gname, states in rec.groups.items():
        g = built.groups[gname]
        w, h = g.topology.width, g.topology.height
        for st in [states] if isinstance(states, str) else states:
            series.append(Series(f"groups/{gname}/{st}", g.states[st], attrs={
                "shape": [w, h], "neuron_type": g.spec.neuron_type.type}))
    for cname, states in rec.connections.items():
        c = built.connections[cname]
        for st in [states] if isinstance(states, str) else states:
            series.append(Series(f"connections/{cname}/{st}", c.states[st], attrs={
                "synapse_type": c.spec.component("synapse").type, "source": c.source.name,
                "target": c.target.name}))
    episode_series: list[EpisodeSeries] = []
    group_attrs: dict[str, dict[str, Any]] = {}
    wanted = rec.modules if rec.modules is not None else list(built.modules)
    for pname in wanted:
        bm = built.modules[pname]
        extra = bm.module.dataset_attrs()
        for key, arr in bm.module.recordables().items():
            series.append(Series(f"modules/{pname}/{key}", arr, dtype="float64",
                                 attrs=extra.get(key, {})))
        for key, shape in bm.module.episode_recordables().items():
            episode_series.append(EpisodeSeries(f"modules/{pname}/{key}", tuple(shape),
                                                attrs=extra.get(key, {})))
        group_attrs[f"modules/{pname}"] = {"module_type": bm.module.type_name,
                                           **bm.module.trace_attrs()}
    for c in built.connections.values():  # static connectivity, for connection plots
        group_attrs.setdefault(f"connections/{c.name}", {}).update(
            {"source": c.source.name, "target": c.target.name, "kind": c.spec.kind,
             "synapses": c.n})
    attrs = {
        "neurosim_version": __version__,
        "system_name": spec.name,
        "seed": built.seed,
        "dt": spec.dt,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "system_yaml": dump(spec),
        "record_every": rec.every,
        "backend": built.backend,
    }
    return Recorder(path, attrs, series, episode_series, group_attrs=group_attrs, dt=spec.dt,
                    flush_seconds=rec.flush_seconds)


def run(spec: SystemSpec, out: str | Path | None, ticks: int | None = None,
        seed: int | None = None, progress: Callable[[int], None] | None = None,
        checkpoint: str | Path | None = None, restore: str | Path | None = None) -> Simulator:
    """Build and run ``spec``, writing the trace to ``out`` (``None``: no trace).

    Everything that can fail on bad input (validation, build, module set-up) happens before the
    output file is opened, so a bad config never leaves a truncated trace behind; an output that
    cannot be written (a directory, a missing or read-only directory, a file a running process
    writes) is refused first of all, touching nothing there.

    Raises
    ------
    neurosim.errors.ConfigError
        If the spec cannot be built or ``out`` cannot be written.
    """
    if out is not None:
        check_output(Path(out))
    built = build(spec, seed)
    sim = Simulator(built)
    if restore is not None:
        sim.restore(restore)
    recorder = make_recorder(built, out) if out is not None else None
    status = "failed"
    if recorder is not None:
        recorder.open()
    try:
        sim.run(ticks, recorder, progress)
        # saved before finish() closes a running episode for the trace ("stopped", the
        # modules' on_episode_end): a restore continues that episode as the unbroken run does
        if checkpoint is not None:
            sim.save(checkpoint)
        sim.finish()
        status = "complete"
    finally:
        if recorder is not None:
            recorder.close({"status": status, "ticks_run": sim.tick,
                            "episodes_run": len(sim.episodes)})
    return sim
