"""The page's description of a built system (``GET /api/system``) and its panels."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from ..build import Built
from .edits import Param


def _plain(v: Any) -> Any:
    """JSON-safe parameter values: inf and NaN as YAML writes them, tuples as lists."""
    if isinstance(v, float) and not math.isfinite(v):
        return ".nan" if math.isnan(v) else (".inf" if v > 0 else "-.inf")
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def group_fields(built: Built) -> dict[str, list[int]]:
    """Return ``groups/G/STATE`` of every state of every group, with its ``[w, h]``."""
    return {f"groups/{name}/{s}": [g.topology.width, g.topology.height]
            for name, g in built.groups.items() for s in g.states}


def panels(built: Built) -> list[dict[str, Any]]:
    """Return the panels the modules offer (``Module.view_panel``), by process name."""
    out = []
    for pname, bm in built.modules.items():
        panel = bm.module.view_panel()
        if panel is not None:
            out.append({"name": pname, "kind": panel["kind"], "scene": _plain(panel["scene"])})
    return out


def describe(built: Built, file: str, mode: str, ticks: int, record_every: int,
             fields: dict[str, list[int]], params: Iterable[Param],
             panel_list: list[dict[str, Any]]) -> dict[str, Any]:
    """Return ``/api/system``'s JSON for ``built`` (see PROTOCOL.md)."""
    spec = built.spec
    groups = []
    for name, g in built.groups.items():
        nt = g.spec.neuron_type
        groups.append({"name": name, "process": g.process,
                       "shape": [g.topology.width, g.topology.height], "size": g.size,
                       "type": nt.type, "states": list(g.states),
                       "params": _plain(nt.params.model_dump())})
    connections = []
    for name, c in built.connections.items():
        syn = c.spec.component("synapse")
        connections.append({"name": name, "source": c.source.name, "target": c.target.name,
                            "kind": c.spec.kind, "synapse": syn.type, "synapses": c.n,
                            "params": _plain(syn.params.model_dump())})
    modules, processes = [], []
    for pname, proc in spec.processes.items():
        mod = proc.module
        processes.append({"name": pname, "groups": list(proc.groups),
                          "module": None if mod is None else mod.type})
        if mod is not None and mod._module is not None:
            modules.append({"name": pname, "type": mod.type,
                            "params": _plain(mod._module.params.model_dump())})
    ep = spec.episodes
    return {"name": spec.name, "file": file, "mode": mode, "dt": spec.dt, "seed": built.seed,
            "ticks": ticks, "record_every": record_every, "processes": processes,
            "groups": groups, "connections": connections, "modules": modules,
            "fields": [{"name": k, "shape": v} for k, v in fields.items()],
            "parameters": [p.as_json() for p in params], "panels": panel_list,
            "episodes": {"count": ep.count if ep else None, "timeout": ep.timeout if ep else None}}
