"""Changes made from the page: parameters, clamps, and carrying a run over to a rebuilt system.

A parameter change is an override of the system file (the ``--set`` key syntax) checked by the
loader's own validation and by the build; the system is then rebuilt and the simulator's whole
dynamic state carried over (:func:`carry`), so the change acts from the next tick. A clamp is a
``stimuli:`` entry appended for the build (:func:`clamp_stimuli`): the same operation as in the
YAML, on both backends.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..build import Built
from ..errors import ConfigError, Location
from ..simulator import Simulator
from ..spec.load import apply_override, validate
from ..spec.schema import SystemSpec
from ..types.registry import did_you_mean

__all__ = ["Edits", "Param", "carry", "clamp_stimuli"]


@dataclass(frozen=True)
class Param:
    """A numeric parameter the page may change.

    Attributes
    ----------
    path : str
        Its ``--set`` key, e.g. ``processes.ring.groups.ring.neuron.persistence``.
    value : int or float
        The value in the running system (or waiting for a reset, when not live).
    kind : str
        ``"neuron"``, ``"synapse"`` or ``"module"``.
    owner : str
        The group, connection or process it belongs to.
    live : bool
        Whether it acts from the next tick (else at the next reset).
    """

    path: str
    value: float | int
    kind: str
    owner: str
    live: bool

    def as_json(self) -> dict[str, Any]:
        """Return the entry of ``/api/system``'s ``parameters``."""
        return {"path": self.path, "value": _json_number(self.value), "kind": self.kind,
                "owner": self.owner, "live": self.live}


def _json_number(v: float | int) -> float | int | str:
    """JSON has no inf or NaN: those are sent as the strings YAML writes them as."""
    if isinstance(v, float) and not math.isfinite(v):
        return ".nan" if math.isnan(v) else (".inf" if v > 0 else "-.inf")
    return v


def _numeric(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _leaves(prefix: str, data: Mapping[str, Any]) -> Iterator[tuple[str, float | int]]:
    """Yield ``(dotted path, value)`` of every numeric leaf of nested mappings (lists skipped)."""
    for k, v in data.items():
        if _numeric(v):
            yield f"{prefix}.{k}", v
        elif isinstance(v, Mapping):
            yield from _leaves(f"{prefix}.{k}", v)


def parameters(spec: SystemSpec) -> dict[str, Param]:
    """Return every numeric parameter of the neuron types, synapse types and modules, by path."""
    out: dict[str, Param] = {}
    for pname, proc in spec.processes.items():
        for gname, g in proc.groups.items():
            prefix = f"processes.{pname}.groups.{gname}.neuron"
            for path, v in _leaves(prefix, g.neuron_type.params.model_dump()):
                out[path] = Param(path, v, "neuron", gname, True)
        mod = proc.module
        if mod is not None and mod._module is not None:
            prefix = f"processes.{pname}.module.params"
            for path, v in _leaves(prefix, mod._module.params.model_dump()):
                out[path] = Param(path, v, "module", pname, False)
    raw = spec.data().get("connections") or []
    for i, c in enumerate(spec.connections):
        # the key of an unnamed connection is its index: its name is the loader's
        key = c.name if i < len(raw) and raw[i].get("name") == c.name else str(i)
        prefix = f"connections.{key}.synapse"
        for path, v in _leaves(prefix, c.component("synapse").params.model_dump()):
            out[path] = Param(path, v, "synapse", c.name, True)
    return out


def _yaml_number(v: float | int) -> str:
    if isinstance(v, float) and not math.isfinite(v):
        return str(_json_number(v))
    return repr(v)


class Edits:
    """The system as loaded plus the parameter changes made since, as overrides.

    Parameters
    ----------
    spec : SystemSpec
        The system as the command line loaded it (its ``--set`` overrides included).
    """

    def __init__(self, spec: SystemSpec) -> None:
        self._data = copy.deepcopy(spec.data())
        self._pos = dict(spec._positions)
        self._source = spec._source
        self.overrides: dict[str, float | int] = {}
        self.params = parameters(spec)

    def spec(self, live_only: bool = False, stimuli: Sequence[Mapping[str, Any]] = ()
             ) -> SystemSpec:
        """Validate the system with the overrides (only the live ones) and extra ``stimuli``.

        Raises
        ------
        ConfigError
            What the loader says of the edited system.
        """
        data = copy.deepcopy(self._data)
        pos = dict(self._pos)
        for path, value in list(self.overrides.items()):  # /api/yaml reads it from another thread
            if not live_only or self.params[path].live:
                self._apply(data, pos, path, value)
        if stimuli:
            data["stimuli"] = list(data.get("stimuli") or []) + [dict(s) for s in stimuli]
        return validate(data, pos, self._source)

    @staticmethod
    def _apply(data: dict[str, Any], pos: dict[Any, Any], path: str, value: float | int) -> None:
        text = f"{path}={_yaml_number(value)}"
        apply_override(data, pos, text)
        # the messages name the page's change, not a command line
        where = Location(f"<view> set {text}")
        for key, (k, v) in list(pos.items()):
            if str(v.file).startswith("<command line> --set " + path + "="):
                pos[key] = (where, where)
            elif str(k.file).startswith("<command line> --set " + path + "="):
                pos[key] = (where, v)

    def propose(self, path: str, value: Any) -> float | int:
        """Return ``value`` as the number parameter ``path`` takes, or raise ConfigError.

        The value is checked by validating the whole edited system (see :meth:`spec`); the
        caller builds it and calls :meth:`commit`.
        """
        if path not in self.params:
            raise ConfigError(f"unknown parameter '{path}'{did_you_mean(path, list(self.params))}"
                              " (/api/system lists them)")
        if not _numeric(value):
            raise ConfigError(f"parameter '{path}' needs a number, got {value!r}")
        number: float | int = value
        return number

    def commit(self, path: str, value: float | int) -> None:
        """Keep the change of ``path`` (checked by :meth:`propose` and a build)."""
        self.overrides[path] = value
        p = self.params[path]
        self.params[path] = Param(p.path, value, p.kind, p.owner, p.live)

    def trial(self, path: str, value: float | int, live_only: bool,
              stimuli: Sequence[Mapping[str, Any]] = ()) -> SystemSpec:
        """Validate the system as it would be with ``path`` at ``value`` (nothing changes)."""
        old = self.overrides.get(path)
        self.overrides[path] = value
        try:
            return self.spec(live_only, stimuli)
        finally:
            if old is None:
                del self.overrides[path]
            else:
                self.overrides[path] = old


def clamp_stimuli(size: int, group: str, mode: str, cells: np.ndarray | None,
                  value: np.ndarray, first: int, last: int | None) -> list[dict[str, Any]]:
    """Return the ``stimuli:`` entries of one clamp of the page.

    A clamp, add or multiply of the whole group is one entry of that mode. On chosen cells,
    add and multiply leave the others alone by adding 0 and multiplying by 1; a clamp of
    chosen cells is a multiply by 0 there (1 elsewhere) followed by an add of the values
    there, which gives the clamp's values exactly wherever ``act`` is finite (the NaN
    guard stops a run whose ``act`` is not).
    """
    timing: dict[str, Any] = {"from_tick": int(first)}
    if last is not None:
        timing["to_tick"] = int(last)

    def entry(m: str, values: np.ndarray) -> dict[str, Any]:
        return {"group": group, "mode": m, "values": [float(v) for v in values], **timing}

    if cells is None:
        return [entry(mode, np.broadcast_to(value, (size,)))]
    if mode == "clamp":
        mask = np.ones(size)
        mask[cells] = 0.0
        add = np.zeros(size)
        add[cells] = value
        return [entry("multiply", mask), entry("add", add)]
    base = np.zeros(size) if mode == "add" else np.ones(size)
    base[cells] = value
    return [entry(mode, base)]


def carry(old: Simulator, new: Simulator) -> None:
    """Continue ``old``'s run in ``new``, a build of the same system with other parameters.

    Everything :meth:`Simulator.state` holds moves over by name (a parameter may have changed
    how groups are batched, so the pool is laid out again). A connection whose initial
    weights changed takes the new ones as its current weights.

    Raises
    ------
    ConfigError
        When the two builds differ in more than parameters (e.g. the delays' ring depth).
    """
    if not old._started:
        # nothing has run (tick 0, modules not initialised, so some cannot give a state):
        # the new build, equally fresh, is already where the old one stands
        return
    st = old.state()
    if st["layout"] != new.built.layout:
        st = _relayout(st, old.built, new.built)
    new.set_state(st)
    for name, c in new.built.connections.items():
        o = old.built.connections.get(name)
        if o is not None and "weight" in c.states and not np.array_equal(c.weight0, o.weight0):
            c.states["weight"][:] = c.weight0


def _relayout(st: dict[str, Any], old: Built, new: Built) -> dict[str, Any]:
    """Return the state ``st`` of ``old`` with its pool and rings in ``new``'s layout."""
    if new.rings.shape != old.rings.shape or new.pool.shape != old.pool.shape:
        raise ConfigError("this change alters the system's arrays; it needs a reset")
    where = {(g, s): (a, b) for g, s, a, b in new.layout}
    pool = np.zeros_like(new.pool)
    for g, s, a, b in old.layout:
        a2, b2 = where[(g, s)]
        pool[a2:b2] = st["pool"][a:b]
    rings = np.zeros_like(new.rings)
    for name, group in old.groups.items():
        rings[:, :, new.groups[name].cells] = st["rings"][:, :, group.cells]
    return {**st, "pool": pool, "rings": rings, "layout": new.layout}
