"""Safe YAML reading with a source position for every key and value.

PyYAML's safe composer gives every node a ``start_mark``; we convert the node tree to plain
Python data ourselves so that we can (a) reject duplicate keys, which ``yaml.safe_load``
silently accepts, and (b) remember where each value came from, for ``FILE:LINE:COL`` errors.
Tags outside the YAML core schema (``!!python/...``) are rejected by the safe constructor and
never execute anything.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from ..errors import ConfigError, Location

#: Maps a key path (a tuple of str keys and int list indices) to (key location, value location).
Positions = dict[tuple, tuple[Location, Location]]

_TAB_INDENT = re.compile(r"^( *)\t", re.MULTILINE)


class _Loader(yaml.SafeLoader):
    """The safe loader with YAML 1.2 core booleans and floats.

    PyYAML follows YAML 1.1, where ``no``/``off`` are booleans and ``1e-3`` is a string;
    scientists write ``1e-3`` and name things ``off``, so we resolve like YAML 1.2.
    """


#: The same loader on libyaml's C parser (same nodes, marks and data; several times faster).
#: A file it refuses is parsed again with :class:`_Loader`, whose messages are the ones users
#: see (libyaml words some of them differently).
_FastLoader: type[Any] = (
    type("_FastLoader", (yaml.CSafeLoader,), {}) if hasattr(yaml, "CSafeLoader") else _Loader)
_Dumper: type[Any] = getattr(yaml, "CSafeDumper", yaml.SafeDumper)

_cls: Any
for _cls in dict.fromkeys((_Loader, _FastLoader)):  # once each (the same without libyaml)
    _cls.yaml_implicit_resolvers = {
        first: [(tag, rx) for tag, rx in resolvers if tag not in (
            "tag:yaml.org,2002:bool", "tag:yaml.org,2002:float")]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    _cls.add_implicit_resolver(
        "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
        list("tTfF"))
    _cls.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(
            r"""^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?
            |[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$""",
            re.X,
        ),
        list("-+0123456789."),
    )


def _loc(path: str, mark: Any) -> Location:
    return Location(path, mark.line + 1, mark.column + 1)


def read_bytes(path: Path, kind: str, where: Location | None = None) -> bytes:
    """Read an input file; a missing, unreadable or directory path is a ConfigError.

    ``kind`` names what the file should be (``"a YAML file"``), ``where`` the place that named
    it (default: the file itself).
    """
    shown = str(path)
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"file not found: {shown}", where or Location(shown)) from None
    except IsADirectoryError:
        raise ConfigError(f"is a directory, not {kind}: {shown}",
                          where or Location(shown)) from None
    except OSError as exc:
        raise ConfigError(f"cannot read {shown}: {exc.strerror}",
                          where or Location(shown)) from None


def read_text(path: Path, where: Location | None = None) -> str:
    """Read a system file as UTF-8 text.

    Every reason it cannot be used is turned into a ConfigError.
    """
    shown = str(path)
    raw = read_bytes(path, "a YAML file", where)
    if b"\x00" in raw:
        raise ConfigError("binary file, expected YAML text", Location(shown, 1, 1))
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise ConfigError("not UTF-8 text (binary file?), expected YAML",
                          Location(shown, line, 1)) from None
    if not text.strip() or all(ln.lstrip().startswith("#") or not ln.strip()
                               for ln in text.splitlines()):
        raise ConfigError("empty file, expected a YAML mapping", Location(shown, 1, 1))
    m = _TAB_INDENT.search(text)
    if m:
        line = text[: m.start()].count("\n") + 1
        raise ConfigError(
            "tab character in indentation; YAML indents with spaces only",
            Location(shown, line, len(m.group(1)) + 1),
        )
    return text


def parse(text: str, path: str) -> tuple[Any, Positions]:
    """Parse one YAML document into plain data and its position map.

    Parameters
    ----------
    text : str
        The YAML source.
    path : str
        The file name shown in error messages.

    Returns
    -------
    data : Any
        Plain dicts, lists and scalars.
    positions : Positions
        The location of every key and value, by key path.
    """
    try:
        return _parse(_FastLoader, text, path)
    except ConfigError:
        if _FastLoader is _Loader:
            raise
        return _parse(_Loader, text, path)  # raises again, in the Python parser's words


def _parse(cls: type[Any], text: str, path: str) -> tuple[Any, Positions]:
    loader = cls(text)
    positions: Positions = {}
    try:
        node = loader.get_single_node()
        if node is None:
            raise ConfigError("empty document, expected a YAML mapping", Location(path, 1, 1))
        data = _convert(loader, node, (), path, positions)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = _loc(path, mark) if mark else Location(path)
        msg = (exc.problem or exc.context or "invalid YAML").strip()
        if "could not determine a constructor" in (exc.problem or "") or "!!python" in msg:
            msg = f"{msg}; only plain YAML data is allowed (no language-specific tags)"
        raise ConfigError(f"YAML syntax: {msg}", where) from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"YAML syntax: {exc}", Location(path)) from None
    finally:
        loader.dispose()
    positions.setdefault((), (Location(path, 1, 1), Location(path, 1, 1)))
    return data, positions


_PLAIN_TAGS = ("tag:yaml.org,2002:map", "tag:yaml.org,2002:seq")


def _convert(loader: Any, node: yaml.Node, at: tuple, path: str, pos: Positions) -> Any:
    if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)) and node.tag not in _PLAIN_TAGS:
        raise ConfigError(
            f"tag '{node.tag}' is not allowed; only plain YAML data is allowed "
            "(no language-specific tags)", _loc(path, node.start_mark),
            ".".join(map(str, at)) or None)
    if isinstance(node, yaml.MappingNode):
        loader.flatten_mapping(node)  # resolves YAML merge keys (<<)
        out: dict[str, Any] = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=True)
            if not isinstance(key, (str, int, float, bool)) or key is None:
                raise ConfigError("mapping keys must be plain scalars",
                                  _loc(path, key_node.start_mark))
            key = str(key)
            if key in out:
                first = pos[at + (key,)][0]
                raise ConfigError(
                    f"duplicate key '{key}' (first defined at line {first.line})",
                    _loc(path, key_node.start_mark),
                    ".".join(map(str, at + (key,))),
                )
            pos[at + (key,)] = (_loc(path, key_node.start_mark), _loc(path, value_node.start_mark))
            out[key] = _convert(loader, value_node, at + (key,), path, pos)
        return out
    if isinstance(node, yaml.SequenceNode):
        items = []
        for i, item in enumerate(node.value):
            where = _loc(path, item.start_mark)
            pos[at + (i,)] = (where, where)
            items.append(_convert(loader, item, at + (i,), path, pos))
        return items
    return loader.construct_object(node, deep=True)


def parse_scalar(text: str, where: Location) -> Any:
    """Parse a ``--set`` value as a YAML value.

    This way ``1e-3``, ``true`` and ``[1, 2]`` get their types.
    """
    try:
        data, _ = parse(text, where.file) if text.strip() else ("", {})
    except ConfigError as exc:
        raise ConfigError(exc.message, where) from None
    return data


def dump(data: Any) -> str:
    """Write plain data as block-style YAML that :func:`parse` reads back to the same data."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=None,
                     allow_unicode=True)
