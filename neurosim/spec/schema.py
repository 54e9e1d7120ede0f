"""The system schema: pydantic models of every YAML key, and the validation passes.

Validation runs in three passes so that every problem gets a ``FILE:LINE:COL``:

1. the structure (processes, groups, connections, ...) against the models below;
2. each typed component (``neuron:``, ``synapse:``, ``pattern:``, ``module:`` ...) against the
   parameter model of its registered type;
3. cross-references (group names, ports, recorded states, explicit weight shapes).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, Literal, Union, get_args, get_origin

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError

from ..errors import ConfigError, Location
from ..types.base import Params
from ..types.registry import did_you_mean
from .yamlio import Positions

PosInt = Annotated[int, Field(ge=1)]
NonNegInt = Annotated[int, Field(ge=0)]

#: a key path into the system data, e.g. ``("connections", 0, "synapse")``
KeyPath = tuple[str | int, ...]


class Strict(BaseModel):
    """Base of the schema models: unknown keys are errors and no type is coerced silently."""

    model_config = ConfigDict(extra="forbid", strict=True)


@dataclass(frozen=True)
class Component:
    """A typed component after pass 2: its registered class and validated parameters."""

    type: str
    #: the registered class (a neuron, synapse, pattern, arborization, function or module type)
    cls: Any
    params: Params
    path: KeyPath


class TopologySpec(Strict):
    """``topology:`` of a group: a rectangle (optionally wrapped) or sparse lattice sites."""

    type: Literal["rect", "sparse"] = "rect"
    wrap_x: bool = False
    wrap_y: bool = False
    points: list[Annotated[list[int], Field(min_length=2, max_length=2)]] | None = None


class GroupSpec(Strict):
    """A neuron group: ``shape`` [width, height] (IQR hcount × vcount), one neuron type."""

    shape: Annotated[list[PosInt], Field(min_length=1, max_length=2)] | PosInt = 1
    topology: TopologySpec | None = None
    neuron: dict[str, Any] | str = "linear_threshold"
    reset: Literal["episode", "never"] = "never"
    doc: str = ""

    _path: KeyPath = PrivateAttr(default=())
    _neuron: Component | None = PrivateAttr(default=None)

    @property
    def width_height(self) -> tuple[int, int]:
        """(width, height) of the lattice."""
        if isinstance(self.shape, int):
            return self.shape, 1
        return (self.shape[0], self.shape[1] if len(self.shape) > 1 else 1)

    @property
    def neuron_type(self) -> Component:
        """The resolved neuron type."""
        assert self._neuron is not None
        return self._neuron


class ModuleSpec(Strict):
    """``module:`` of a process: a registered module type, its params and port bindings."""

    type: str
    params: dict[str, Any] = {}
    inputs: dict[str, str] = {}
    outputs: dict[str, str] = {}

    _module: Component | None = PrivateAttr(default=None)


class ProcessSpec(Strict):
    """A process: groups (and at most one module) updated every ``every`` ticks from ``offset``."""

    every: PosInt = 1
    offset: NonNegInt = 0
    module: ModuleSpec | None = None
    groups: dict[str, GroupSpec] = {}
    doc: str = ""


WeightsValue = list[Any] | str | dict[str, Any] | float | int


class ConnectionSpec(Strict):
    """A connection between two groups (IQR: pattern × arborization × functions × synapse)."""

    #: empty in the file means unnamed: the loader names it ``source->target``
    name: str = ""
    source: str
    target: str
    kind: Literal["excitatory", "inhibitory", "modulatory"] = "excitatory"
    synapse: dict[str, Any] | str = {"type": "fixed"}
    pattern: dict[str, Any] | str = {"type": "all_to_all"}
    arborization: dict[str, Any] | str = {"type": "rect"}
    delay: dict[str, Any] | str = {"type": "uniform"}
    attenuation: dict[str, Any] | str = {"type": "uniform"}
    weights: WeightsValue | None = None
    feedback: dict[str, str] = {}
    reset: Literal["episode", "never"] = "never"
    doc: str = ""

    _path: KeyPath = PrivateAttr(default=())
    _c: dict[str, Component] = PrivateAttr(default_factory=dict)

    def component(self, field: str) -> Component:
        """Return the resolved component of ``field``.

        ``field`` is one of synapse, pattern, arborization, delay, attenuation.
        """
        return self._c[field]


class StimulusSpec(Strict):
    """IQR state manipulation: clamp, add to or multiply a group's ``act`` after its update."""

    group: str
    mode: Literal["clamp", "add", "multiply"] = "clamp"
    values: list[Any] | float = 1.0
    from_tick: NonNegInt = 0
    to_tick: NonNegInt | None = None
    every: PosInt = 1


class EventSpec(Strict):
    """An event detector: a ``kind`` event each time ``group``'s activity rises to ``threshold``."""

    group: str
    kind: str
    threshold: float = 0.5
    payload: list[str] = []


class RecordSpec(Strict):
    """What goes into the trace and how often."""

    every: PosInt = 1
    groups: dict[str, list[str] | str] = {}
    connections: dict[str, list[str] | str] = {}
    modules: list[str] | None = None
    events: list[EventSpec] = []
    flush_seconds: Annotated[float, Field(gt=0)] = 1.0


class EpisodeSpec(Strict):
    """Episodes: a run is ``count`` episodes, each ending by a module or after ``timeout`` ticks."""

    count: PosInt | None = None
    timeout: PosInt | None = None
    first_timeout: PosInt | None = None


class SystemSpec(Strict):
    """A whole system file (docs/design.md §4)."""

    neurosim: Literal[1] = 1
    name: str = "system"
    doc: str = ""
    dt: Annotated[float, Field(gt=0)] = 1 / 30
    ticks: PosInt | None = None
    #: at most 2**64 - 1: the trace stores it as a 64-bit unsigned integer
    seed: Annotated[int, Field(ge=0, lt=2**64)] = 0
    #: the tick's backend (docs/design.md §3); None: compiled when numba imports, else numpy
    backend: Literal["numpy", "compiled"] | None = None
    #: threads for the compiled backend's large connections (rows split; same results)
    threads: PosInt = 1
    plugins: list[str] = []
    include: list[str] = []
    processes: dict[str, ProcessSpec] = {}
    connections: list[ConnectionSpec] = []
    stimuli: list[StimulusSpec] = []
    record: RecordSpec = RecordSpec()
    episodes: EpisodeSpec | None = None

    _positions: Positions = PrivateAttr(default_factory=dict)
    _source: str = PrivateAttr(default="")
    _data: dict[str, Any] = PrivateAttr(default_factory=dict)

    def where(self, path: KeyPath, key: bool = False) -> Location:
        """Return the source location of ``path`` (or of its nearest ancestor that has one)."""
        return locate(self._positions, path, key, self._source)

    def at(self, path: KeyPath, key: bool = False) -> tuple[Location, str]:
        """Return ``(where(path, key), dotted path)``: the location and key of a ConfigError."""
        return self.where(path, key), ".".join(map(str, path))

    @property
    def run_ticks(self) -> int:
        """The default run length: ``ticks``, else episodes × timeout, else 1000."""
        if self.ticks is not None:
            return self.ticks
        ep = self.episodes
        if ep and ep.count and ep.timeout:
            return (ep.first_timeout or ep.timeout) + (ep.count - 1) * ep.timeout
        return 1000

    def groups(self) -> dict[str, GroupSpec]:
        """All groups of all processes, by name."""
        return {g: gs for p in self.processes.values() for g, gs in p.groups.items()}

    def data(self) -> dict[str, Any]:
        """Return the resolved plain data this spec came from.

        Includes are merged and overrides applied.
        """
        return self._data


def locate(positions: Positions, path: KeyPath, key: bool, source: str) -> Location:
    """Find the location of ``path`` in a position map, walking up to the nearest known parent."""
    p = tuple(path)
    while p:
        if p in positions:
            k, v = positions[p]
            return k if key else v
        p = p[:-1]
    if () in positions:
        return positions[()][0]
    return Location(source)


# --- pydantic error → ConfigError ----------------------------------------------------------


def _unwrap(ann: Any) -> list[Any]:
    """Return the candidate classes an annotation can hold (through Optional, Union, Annotated)."""
    origin = get_origin(ann)
    if origin is Annotated:
        return _unwrap(get_args(ann)[0])
    if origin is Union or str(origin) == "types.UnionType":
        out: list[Any] = []
        for a in get_args(ann):
            out += _unwrap(a)
        return out
    return [ann]


def _allowed_keys(model: type[BaseModel], loc: KeyPath) -> list[str]:
    """Return the field names allowed at ``loc`` (relative to ``model``), for 'did you mean'."""
    candidates: list[Any] = [model]
    for part in loc:
        nxt: list[Any] = []
        for c in candidates:
            if isinstance(c, type) and issubclass(c, BaseModel):
                f = c.model_fields.get(str(part))
                if f is not None:
                    nxt += _unwrap(f.annotation)
            else:
                origin = get_origin(c)
                if origin in (dict, list):
                    nxt += _unwrap(get_args(c)[-1])
        candidates = nxt
    keys: list[str] = []
    for c in candidates:
        if isinstance(c, type) and issubclass(c, BaseModel):
            keys += list(c.model_fields)
    return keys


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) < 60 else text[:57] + "..."


def convert_errors(
    exc: ValidationError, model: type[BaseModel], prefix: KeyPath, positions: Positions,
    source: str,
) -> list[ConfigError]:
    """Turn pydantic errors at ``prefix`` into ConfigErrors with locations and hints."""
    out: list[ConfigError] = []
    for err in exc.errors():
        loc = tuple(x for x in err["loc"] if not (isinstance(x, str) and (
            x.startswith("function-") or x in ("list[any]", "str", "dict[str,any]", "int", "float",
                                               "list[int]", "bool"))))
        # pydantic names union branches in loc, e.g. ('shape', 'list[...]', 0); drop them
        loc = tuple(x for x in loc if not (isinstance(x, str) and ("[" in x or x.startswith(
            "constrained"))))
        path = prefix + loc
        dotted = ".".join(map(str, path))
        if err["type"] == "extra_forbidden":
            bad = str(loc[-1])
            allowed = _allowed_keys(model, loc[:-1])
            parent = ".".join(map(str, path[:-1])) or "the top level"
            hint = did_you_mean(bad, allowed)
            msg = f"unknown key '{bad}' in {parent}{hint}"
            if allowed and not hint:
                msg += f"; allowed: {', '.join(allowed)}"
            out.append(ConfigError(msg, locate(positions, path, True, source), dotted))
        elif err["type"] == "missing":
            out.append(ConfigError("required key is missing", locate(positions, path, True, source),
                                   dotted))
        else:
            msg = err["msg"]
            if "input" in err and not isinstance(err["input"], (dict, list)):
                msg += f" (got {_describe(err['input'])})"
            out.append(ConfigError(msg, locate(positions, path, False, source), dotted))
    return _best_per_key(out, [e["type"] for e in exc.errors()])


def _best_per_key(errors: list[ConfigError], kinds: list[str]) -> list[ConfigError]:
    """Keep one message per key, and drop union branches that merely disagree on the type.

    A value checked against ``list[int] | int`` fails both branches; the useful message is the
    branch that matched the type (e.g. "must be >= 1"), not "should be a valid list".
    """
    ranked = sorted(zip(errors, kinds, strict=True), key=lambda ek: ek[1].endswith("_type"))
    # every key that has a deeper key below it (a set: comparing all pairs was quadratic, and
    # 2,000 broken connections took 30 s)
    parents = {".".join(parts[:i]) for parts in ((e.key or "").split(".") for e in errors)
               for i in range(1, len(parts))}
    seen: set[str] = set()
    unique: list[ConfigError] = []
    for e, kind in ranked:
        key = e.key or ""
        deeper = key in parents
        if key in seen or (kind.endswith("_type") and deeper):
            continue
        seen.add(key)
        unique.append(e)
    order = {id(e): i for i, e in enumerate(errors)}
    return sorted(unique, key=lambda e: order[id(e)])
