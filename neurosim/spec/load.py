"""Loading a system.

Read YAML, merge includes, apply ``--set`` overrides, validate, resolve types.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from pydantic import BaseModel, ValidationError

from ..errors import ConfigError, ConfigErrors, Location
from ..types import registry as reg
from ..types.base import Params
from . import yamlio
from .schema import Component, ConnectionSpec, KeyPath, SystemSpec, convert_errors
from .yamlio import Positions

M = TypeVar("M", bound=BaseModel)

#: list-valued top-level keys whose entries from includes are concatenated, not replaced
CONCAT_KEYS = ("connections", "stimuli", "plugins")


def _merge(base: Any, over: Any, at: KeyPath, base_pos: Positions, over_pos: Positions) -> Any:
    """Deep-merge ``over`` onto ``base``: mappings merge, lists of CONCAT_KEYS append."""
    if isinstance(base, dict) and isinstance(over, dict):
        out = dict(base)
        for k, v in over.items():
            if k in out:
                out[k] = _merge(out[k], v, at + (k,), base_pos, over_pos)
            else:
                out[k] = v
                _move_positions(over_pos, base_pos, at + (k,), at + (k,))
        if at in over_pos:  # the overriding mapping's position wins; else the base's stays
            base_pos[at] = over_pos[at]
        return out
    if isinstance(base, list) and isinstance(over, list) and len(at) == 1 and at[0] in CONCAT_KEYS:
        n = len(base)
        for i in range(len(over)):
            _move_positions(over_pos, base_pos, at + (i,), at + (n + i,))
        return base + [v for v in over if not (at[0] == "plugins" and v in base)]
    _drop_positions(base_pos, at)
    _move_positions(over_pos, base_pos, at, at)
    return over


def _move_positions(src: Positions, dst: Positions, old: KeyPath, new: KeyPath) -> None:
    n = len(old)
    for p, v in src.items():
        if p[:n] == old:
            dst[new + p[n:]] = v


def _drop_positions(pos: Positions, at: KeyPath) -> None:
    n = len(at)
    for p in [p for p in pos if p[:n] == at and len(p) > n]:
        del pos[p]


#: Most files one system may include, all levels together: a file may include another
#: several times (a diamond), so without a bound ten lines could ask for 10⁹ reads.
INCLUDE_LIMIT = 100


def read_system(
    path: str | Path, seen: tuple[Path, ...] = (), where: Location | None = None,
    reads: list[int] | None = None,
) -> tuple[dict[str, Any], Positions]:
    """Read a system file and, recursively, its ``include:`` files (relative to the includer).

    ``reads`` counts the included files of the whole system (see :data:`INCLUDE_LIMIT`).
    """
    path = Path(path)
    text = yamlio.read_text(path, where)
    data, pos = yamlio.parse(text, str(path))
    return merge_includes(data, pos, str(path), path.parent, seen + (path.resolve(),), reads)


def merge_includes(
    data: Any, pos: Positions, name: str, base: Path, seen: tuple[Path, ...] = (),
    reads: list[int] | None = None,
) -> tuple[dict[str, Any], Positions]:
    """Merge the ``include:`` files of parsed system data (paths relative to ``base``)."""
    reads = [0] if reads is None else reads
    if not isinstance(data, dict):
        raise ConfigError(f"expected a mapping of system keys, got {type(data).__name__}",
                          Location(name, 1, 1))
    includes = data.get("include", [])
    if isinstance(includes, str):
        includes = [includes]
    if not isinstance(includes, list):
        raise ConfigError("include must be a list of file paths", pos[("include",)][1], "include")
    merged: dict[str, Any] = {}
    merged_pos: Positions = {}
    for i, inc in enumerate(includes):
        at = pos.get(("include", i), pos[("include",)])[1]
        if not isinstance(inc, str):
            raise ConfigError("an include entry must be a file path", at, f"include.{i}")
        target = (base / inc).resolve()
        if target in seen:
            raise ConfigError(f"include cycle: {inc}", at, f"include.{i}")
        reads[0] += 1
        if reads[0] > INCLUDE_LIMIT:
            raise ConfigError(f"more than {INCLUDE_LIMIT} included files in one system",
                              at, f"include.{i}")
        sub, sub_pos = read_system(target, seen, at, reads)
        sub.pop("include", None)
        merged = _merge(merged, sub, (), merged_pos, sub_pos)
    own = {k: v for k, v in data.items() if k != "include"}
    merged = _merge(merged, own, (), merged_pos, pos)
    if includes:
        merged["include"] = includes
        _move_positions(pos, merged_pos, ("include",), ("include",))
    merged_pos[()] = pos[()]
    return merged, merged_pos


def apply_override(data: dict[str, Any], pos: Positions, text: str) -> None:
    """Apply one ``KEY=VALUE`` override (dotted path; list entries by index or by ``name``)."""
    where = Location(f"<command line> --set {text}")
    if "=" not in text:
        raise ConfigError("an override must look like KEY=VALUE, e.g. seed=3", where)
    key, value = text.split("=", 1)
    parts = key.strip().split(".")
    if not key.strip() or any(not p for p in parts):
        raise ConfigError(f"bad key '{key}' in override", where)
    node: Any = data
    path: KeyPath = ()
    for i, name in enumerate(parts):
        last = i == len(parts) - 1
        part: str | int = name
        if isinstance(node, list):
            idx = _list_index(node, name)
            if idx is None:
                names = [str(x.get("name")) for x in node if isinstance(x, dict) and "name" in x]
                raise ConfigError(
                    f"no entry '{name}' in {'.'.join(map(str, path))}"
                    f"{reg.did_you_mean(name, names)}",
                    where, key)
            part = idx
        elif not isinstance(node, dict):
            raise ConfigError(f"'{'.'.join(map(str, path))}' is not a mapping", where, key)
        path += (part,)
        if last:
            node[part] = yamlio.parse_scalar(value, where)
            _drop_positions(pos, path)
            pos[path] = (where, where)
        else:
            if isinstance(node, dict) and not isinstance(node.get(part), (dict, list)):
                node[part] = {}
            node = node[part]


def _list_index(items: list[Any], part: str) -> int | None:
    if part.lstrip("-").isdigit():
        i = int(part)
        return i if -len(items) <= i < len(items) else None
    for i, x in enumerate(items):
        if isinstance(x, dict) and x.get("name") == part:
            return i
    return None


def load(path: str | Path, overrides: Sequence[str] = (), seed: int | None = None,
         ticks: int | None = None) -> SystemSpec:
    """Load, merge, override and validate a system file.

    Parameters
    ----------
    path : str or Path
        The system YAML file.
    overrides : list of str
        ``KEY=VALUE`` strings (``--set``), applied after includes and before validation.
    seed, ticks : int, optional
        Shortcuts for the ``seed`` and ``ticks`` overrides (CLI ``--seed``/``--ticks``).

    Returns
    -------
    SystemSpec
        The validated spec with every typed component resolved.

    Raises
    ------
    ConfigError
        For every problem, with ``FILE:LINE:COL``; several at once as :class:`ConfigErrors`.
    """
    data, pos = read_system(path)
    texts = list(overrides)
    if seed is not None:
        texts.append(f"seed={seed}")
    if ticks is not None:
        texts.append(f"ticks={ticks}")
    for text in texts:
        apply_override(data, pos, text)
    return validate(data, pos, str(path))


def loads(text: str, name: str = "<string>", base: str | Path | None = None) -> SystemSpec:
    """Validate a system given as YAML text (includes relative to ``base``, default the cwd)."""
    data, pos = yamlio.parse(text, name)
    data, pos = merge_includes(data, pos, name, Path(base) if base is not None else Path.cwd())
    return validate(data, pos, name)


def validate(data: dict[str, Any], pos: Positions, source: str) -> SystemSpec:
    """Run the three validation passes on merged plain data."""
    data = _expand_shorthands(copy.deepcopy(data))
    try:
        spec = validate_strict(SystemSpec, data)
    except ValidationError as exc:
        raise ConfigErrors(convert_errors(exc, SystemSpec, (), pos, source)) from None
    spec._positions, spec._source, spec._data = pos, source, data
    from ..plugins import load_plugins

    load_plugins(spec)
    errors: list[ConfigError] = []
    _resolve_components(spec, errors)
    if not errors:
        from .checks import check_references

        check_references(spec, errors)
    if errors:
        raise ConfigErrors(errors)
    return spec


def validate_strict(model: type[M], data: Any) -> M:
    """Validate YAML data strictly, as JSON (the loader's and the IQR importer's one way).

    No silent coercion ("3" is not 3, true is not 1), but YAML sequences do fill tuple fields
    (pydantic's strict Python mode would refuse them).
    """
    return model.model_validate_json(json.dumps(data, allow_nan=True), strict=True)


_COMPONENT_FIELDS = {
    "synapse": reg.SYNAPSES,
    "pattern": reg.PATTERNS,
    "arborization": reg.ARBORIZATIONS,
    "delay": reg.FUNCTIONS,
    "attenuation": reg.FUNCTIONS,
}


#: the type a component has when its mapping names none (IQR's defaults for new objects)
DEFAULT_TYPES = {"neuron": "linear_threshold", "synapse": "fixed", "pattern": "all_to_all",
                 "arborization": "rect", "delay": "uniform", "attenuation": "uniform"}


def _expand_shorthands(data: dict[str, Any]) -> dict[str, Any]:
    """Expand component shorthands in place and return ``data``.

    ``neuron: sigmoid`` means ``neuron: {type: sigmoid}``; a mapping without ``type`` gets
    the default type (so ``--set connections.x.synapse.weight=0.5`` works on a default synapse).
    """

    def fill(holder: dict[str, Any], key: str) -> None:
        v = holder.get(key)
        if isinstance(v, str):
            holder[key] = {"type": v}
        elif isinstance(v, dict) and "type" not in v:
            v["type"] = DEFAULT_TYPES[key]

    def entries(holder: dict[str, Any], key: str, kind: type) -> list[Any]:
        # a holder of the wrong type is left as it is, for the schema to refuse at its line
        if not isinstance(holder.get(key), kind):
            return []
        v: Any = holder[key]
        return list(v.values()) if isinstance(v, dict) else list(v)

    for proc in entries(data, "processes", dict):
        if isinstance(proc, dict):
            for g in entries(proc, "groups", dict):
                if isinstance(g, dict):
                    fill(g, "neuron")
    for c in entries(data, "connections", list):
        if isinstance(c, dict):
            for f in _COMPONENT_FIELDS:
                fill(c, f)
    return data


def resolve(registry: reg.Registry[Any], raw: dict[str, Any] | str, path: KeyPath,
            spec: SystemSpec, errors: list[ConfigError], params_key: str | None = None,
            model_attr: str = "Params") -> Component | None:
    """Validate one ``{type: NAME, ...params}`` mapping against its registered type."""
    raw = {"type": raw} if isinstance(raw, str) else dict(raw)
    if "type" not in raw:
        errors.append(ConfigError(f"missing 'type' (one of: {', '.join(registry.names())})",
                                  *spec.at(path, key=True)))
        return None
    name: str = raw.pop("type")
    try:
        cls = registry.get(name, *spec.at(path + ("type",)))
    except ConfigError as exc:
        errors.append(exc)
        return None
    if params_key is not None:
        raw = raw.get(params_key) or {}
        path = path + (params_key,)
    model: type[Params] = getattr(cls, model_attr, cls.Params)
    try:
        params = validate_strict(model, raw)
    except ValidationError as exc:
        errors.extend(convert_errors(exc, model, path, spec._positions, spec._source))
        return None
    check = getattr(cls, "check", None)
    msg = check(params) if check else None
    if msg:
        errors.append(ConfigError(msg, *spec.at(path)))
        return None
    return Component(name, cls, params, path)


def _resolve_components(spec: SystemSpec, errors: list[ConfigError]) -> None:
    seen: dict[str, str] = {}
    for pname, proc in spec.processes.items():
        if proc.module is not None:
            mpath = ("processes", pname, "module")
            raw = {"type": proc.module.type, "params": proc.module.params}
            proc.module._module = resolve(reg.MODULES, raw, mpath, spec, errors, "params")
        for gname, g in proc.groups.items():
            g._path = ("processes", pname, "groups", gname)
            if gname in seen:
                errors.append(ConfigError(
                    f"group '{gname}' is defined in processes '{seen[gname]}' and '{pname}'; "
                    "group names are global", *spec.at(g._path, key=True)))
            seen[gname] = pname
            g._neuron = resolve(reg.NEURONS, g.neuron, g._path + ("neuron",), spec, errors)
    for i, c in enumerate(spec.connections):
        c._path = ("connections", i)
        for f, registry in _COMPONENT_FIELDS.items():
            # delay and attenuation functions validate against their role's ranges
            attr = {"delay": "DelayParams", "attenuation": "AttenuationParams"}.get(f, "Params")
            comp = resolve(registry, getattr(c, f), c._path + (f,), spec, errors,
                           model_attr=attr)
            if comp is not None:
                c._c[f] = comp
    _name_connections(spec.connections)


def _name_connections(conns: list[ConnectionSpec]) -> None:
    """Give unnamed connections the name ``source->target`` (``#2``, ``#3`` for repeats).

    Repeats are numbered in the order of their content, not of the file, so that the names (and
    everything keyed by them) do not depend on the order connections are written in.
    """
    import json

    unnamed = [c for c in conns if not c.name]
    unnamed.sort(key=lambda c: json.dumps(c.model_dump(exclude={"name"}), sort_keys=True,
                                          default=str))
    counts: dict[str, int] = {}
    for c in unnamed:
        base = f"{c.source}->{c.target}"
        counts[base] = counts.get(base, 0) + 1
        c.name = base if counts[base] == 1 else f"{base}#{counts[base]}"


def dump(spec: SystemSpec) -> str:
    """Return the resolved system as YAML.

    Includes are merged, overrides applied and defaults filled in.
    """
    data = spec.model_dump(mode="json", exclude={"include"})
    data["connections"] = [
        {k: v for k, v in c.items() if v is not None} for c in data["connections"]
    ]
    return yamlio.dump(data)


def load_weights(value: Any, where: Location, key: str, base: Path) -> np.ndarray:
    """Read explicit weights: an inline (nested) list, a ``.npy`` file or an ``.h5`` dataset.

    ``.h5`` files are given as ``{file: w.h5, dataset: name}`` or as a path to a file with a
    single dataset. Relative paths are relative to the system file.
    """
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return np.asarray(float(value))
    if isinstance(value, list):
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (ValueError, TypeError):
            raise ConfigError("weights must be a rectangular list of numbers", where, key) from None
        return arr
    dataset = None
    if isinstance(value, dict):
        extra = set(value) - {"file", "dataset"}
        if extra or "file" not in value:
            raise ConfigError("weights mapping takes 'file' and optional 'dataset'", where, key)
        value, dataset = value["file"], value.get("dataset")
    fpath = Path(value) if Path(value).is_absolute() else base / value
    if not fpath.exists():
        raise ConfigError(f"weights file not found: {fpath}", where, key)
    try:
        if fpath.suffix == ".npy":
            return np.asarray(np.load(fpath, allow_pickle=False), dtype=np.float64)
        if fpath.suffix in (".h5", ".hdf5"):
            import h5py

            with h5py.File(fpath, "r") as f:
                if dataset is None:
                    names = [k for k in f if isinstance(f[k], h5py.Dataset)]
                    if len(names) != 1:
                        raise ConfigError(
                            f"{fpath} holds {len(names)} datasets; name one with "
                            "{file: ..., dataset: ...}", where, key)
                    dataset = names[0]
                if dataset not in f:
                    raise ConfigError(f"no dataset '{dataset}' in {fpath}", where, key)
                return np.asarray(f[dataset][()], dtype=np.float64)
    except ConfigError:
        raise
    except Exception as exc:  # a corrupt file is user input, not a crash
        raise ConfigError(f"cannot read weights from {fpath}: {exc}", where, key) from None
    raise ConfigError(f"weights file must be .npy or .h5, got {fpath.name}", where, key)
