"""Pass 3 of validation: cross-references between the parts of a system."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..errors import ConfigError
from ..types.registry import did_you_mean
from .schema import GroupSpec, KeyPath, SystemSpec


def _ref(spec: SystemSpec, name: str, path: KeyPath, known: Mapping[str, Any], what: str,
         errors: list[ConfigError]) -> bool:
    if name in known:
        return True
    errors.append(ConfigError(
        f"no {what} named '{name}'{did_you_mean(name, known)}", *spec.at(path)))
    return False


def check_references(spec: SystemSpec, errors: list[ConfigError]) -> None:
    """Check group names, ports, stimuli, records and explicit weight shapes."""
    groups = spec.groups()
    for c in spec.connections:
        for end in ("source", "target"):
            _ref(spec, getattr(c, end), c._path + (end,), groups, "group", errors)
        syn = c._c.get("synapse")
        if syn is not None and c.target in groups:
            tgt_states = groups[c.target].neuron_type.cls.feedback
            binding = {**syn.cls.feedback, **c.feedback}
            for fb in c.feedback:
                if fb not in syn.cls.feedback:
                    errors.append(ConfigError(
                        f"synapse type '{syn.type}' has no feedback input '{fb}'"
                        f"{did_you_mean(fb, syn.cls.feedback)}",
                        *spec.at(c._path + ("feedback", fb), key=True)))
            for fb, state in binding.items():
                if fb in syn.cls.feedback and state not in tgt_states:
                    errors.append(ConfigError(
                        f"synapse '{syn.type}' reads feedback '{fb}' from state '{state}', but "
                        f"target '{c.target}' ({groups[c.target].neuron_type.type}) offers "
                        f"{', '.join(tgt_states)}", *spec.at(c._path + ("synapse",))))
    names = [c.name for c in spec.connections]
    for c in spec.connections:
        if names.count(c.name) > 1:
            errors.append(ConfigError(f"two connections are named '{c.name}'",
                                      *spec.at(c._path + ("name",))))
    for pname, proc in spec.processes.items():
        m = proc.module
        if m is None:
            continue
        for side in ("inputs", "outputs"):
            for port, gname in getattr(m, side).items():
                _ref(spec, gname, ("processes", pname, "module", side, port), groups, "group",
                     errors)
    for i, s in enumerate(spec.stimuli):
        if _ref(spec, s.group, ("stimuli", i, "group"), groups, "group", errors):
            n = _size(groups[s.group])
            if isinstance(s.values, list):
                import numpy as np

                try:
                    size = np.asarray(s.values, dtype=float).size
                except (TypeError, ValueError):
                    size = -1
                if size != n:
                    errors.append(ConfigError(
                        f"values must be one number or {n} numbers for group '{s.group}' "
                        f"(got {size if size >= 0 else 'a non-numeric list'})",
                        *spec.at(("stimuli", i, "values"))))
            if s.to_tick is not None and s.to_tick < s.from_tick:
                errors.append(ConfigError("to_tick must be >= from_tick",
                                          *spec.at(("stimuli", i, "to_tick"))))
    path: KeyPath
    for gname, states in spec.record.groups.items():
        path = ("record", "groups", gname)
        if _ref(spec, gname, path, groups, "group", errors):
            allowed = groups[gname].neuron_type.cls.all_states()
            _once(states, path, spec, errors)
            for j, st in enumerate([states] if isinstance(states, str) else states):
                if st not in allowed:
                    errors.append(ConfigError(
                        f"group '{gname}' has no state '{st}'{did_you_mean(st, allowed)}; "
                        f"states: {', '.join(allowed)}", spec.where(path + (j,)),
                        ".".join(map(str, path))))
    conns = {c.name: c for c in spec.connections}
    for cname, states in spec.record.connections.items():
        path = ("record", "connections", cname)
        if _ref(spec, cname, path, conns, "connection", errors):
            syn = conns[cname]._c["synapse"]
            _once(states, path, spec, errors)
            for j, st in enumerate([states] if isinstance(states, str) else states):
                if st not in syn.cls.states:
                    errors.append(ConfigError(
                        f"synapse '{syn.type}' of '{cname}' has no state '{st}'"
                        f"{did_you_mean(st, syn.cls.states)}; states: "
                        f"{', '.join(syn.cls.states) or 'none'}", spec.where(path + (j,)),
                        ".".join(map(str, path))))
    for i, ev in enumerate(spec.record.events):
        path = ("record", "events", i)
        _ref(spec, ev.group, path + ("group",), groups, "group", errors)
        for j, g in enumerate(ev.payload):
            _ref(spec, g, path + ("payload", j), groups, "group", errors)
    modules = {p: proc.module for p, proc in spec.processes.items() if proc.module is not None}
    for j, mname in enumerate(spec.record.modules or []):
        _ref(spec, mname, ("record", "modules", j), modules, "process with a module", errors)
    _once(spec.record.modules or [], ("record", "modules"), spec, errors)


def _once(states: list[str] | str, path: KeyPath, spec: SystemSpec,
          errors: list[ConfigError]) -> None:
    """Refuse a state (or module) listed twice: it would be recorded twice, refused mid-build."""
    if isinstance(states, list):
        seen: set[str] = set()  # not states[:j]: a list of thousands would be quadratic
        for j, st in enumerate(states):
            if st in seen:
                errors.append(ConfigError(f"'{st}' is listed twice",
                                          spec.where(path + (j,)), ".".join(map(str, path))))
            seen.add(st)


def _size(g: GroupSpec) -> int:
    if g.topology is not None and g.topology.type == "sparse":
        return len(g.topology.points or [])
    w, h = g.width_height
    return w * h
