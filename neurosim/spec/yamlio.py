"""Safe YAML reading with a source position for every key and value.

PyYAML's safe composer gives every node a ``start_mark``; we convert the node tree to plain
Python data ourselves so that we can (a) reject duplicate keys, which ``yaml.safe_load``
silently accepts, and (b) remember where each value came from, for ``FILE:LINE:COL`` errors.
Tags outside the YAML core schema (``!!python/...``) are rejected by the safe constructor and
never execute anything.

A system file is untrusted input. Aliases are counted as they are composed: together they may
add at most :data:`ALIAS_NODE_LIMIT` nodes to the document (a dozen lines of nested aliases
would otherwise expand to 10⁹ nodes, the "billion laughs"), an alias may not refer to a node
that contains it, and no document nests deeper than :data:`DEPTH_LIMIT` levels. The limit is on
the nodes aliases *add*, not on the document's own nodes, so a large file (inline weights) costs
only what its bytes say, and it is absolute rather than a ratio, so a small file cannot buy a
large expansion. Converting nodes costs about 5 µs each (with their positions), so the
worst a file can cost through aliases is about half a second; a 100 × 100 weight matrix can
still be shared nine times.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Any

import yaml

from ..errors import ConfigError, Location

#: Maps a key path (a tuple of str keys and int list indices) to (key location, value location).
Positions = dict[tuple, tuple[Location, Location]]

_TAB_INDENT = re.compile(r"^( *)\t", re.MULTILINE)
_SURROGATE = re.compile("[\ud800-\udfff]")


#: Most nodes the aliases of one document may add to it, as they expand.
ALIAS_NODE_LIMIT = 100_000
#: Deepest nesting of collections in a document (system files nest about 8 levels).
DEPTH_LIMIT = 100


class _Refused(yaml.MarkedYAMLError):
    """A document the loader will not expand (alias bomb, recursive alias, too deep)."""


class _Recompose(Exception):
    """The C composer's document crosses a limit: compose it again with :class:`_Loader`.

    The C composer counts nothing; :func:`_check_graph` finds that a limit is crossed, and the
    Python composer says where (the alias's own line, which the nodes no longer know).
    """


class _Loader(yaml.SafeLoader):
    """The safe loader with YAML 1.2 core booleans and floats, and aliases counted.

    PyYAML follows YAML 1.1, where ``no``/``off`` are booleans and ``1e-3`` is a string;
    scientists write ``1e-3`` and name things ``off``, so we resolve like YAML 1.2.

    Every composed node's expanded size and depth are known once it is complete, so an alias
    costs its target's expanded size at once, without expanding it: a bomb is refused at the
    alias that crosses :data:`ALIAS_NODE_LIMIT`, in time linear in the file.
    """

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._done: dict[int, tuple[int, int]] = {}  # id(node) -> (expanded size, depth)
        self._open: list[list[int]] = []  # per node being composed: [size, depth] so far
        self._added = 0  # nodes aliases have added so far

    def compose_node(self, parent: Any, index: Any) -> Any:
        """Compose one node, counting its expanded size and depth (see the class notes)."""
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            target = self.anchors.get(event.anchor)
            if target is not None:  # else PyYAML's own "undefined alias" error
                self._alias(event, target)
            return super().compose_node(parent, index)
        if len(self._open) >= DEPTH_LIMIT:
            raise _Refused(None, None, f"nesting deeper than {DEPTH_LIMIT} levels",
                           event.start_mark)
        self._open.append([1, 1])
        node = super().compose_node(parent, index)
        size, depth = self._open.pop()
        self._done[id(node)] = (size, depth)
        self._count(size, depth)
        return node

    def _alias(self, event: Any, target: Any) -> None:
        name = event.anchor
        if id(target) not in self._done:
            raise _Refused(None, None, f"recursive alias '*{name}': it is inside the node "
                           f"anchored as '&{name}' (line {target.start_mark.line + 1}), which "
                           "would contain itself", event.start_mark)
        size, depth = self._done[id(target)]
        self._added += size
        if self._added > ALIAS_NODE_LIMIT:
            raise _Refused(None, None, f"alias '*{name}' expands the document past "
                           f"{ALIAS_NODE_LIMIT:,} added nodes (an alias bomb?); aliases may add "
                           f"at most {ALIAS_NODE_LIMIT:,} nodes", event.start_mark)
        if len(self._open) + depth > DEPTH_LIMIT:
            raise _Refused(None, None, f"alias '*{name}' nests the document deeper than "
                           f"{DEPTH_LIMIT} levels", event.start_mark)
        self._count(size, depth)

    def _count(self, size: int, depth: int) -> None:
        if self._open:  # the parent being composed
            self._open[-1][0] += size
            self._open[-1][1] = max(self._open[-1][1], depth + 1)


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
            "tag:yaml.org,2002:bool", "tag:yaml.org,2002:float",
            "tag:yaml.org,2002:timestamp")]  # YAML 1.2 has no dates: 2024-01-02 is text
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
    except _Recompose:  # refused again by the Python composer, at the alias
        return _parse(_Loader, text, path)


def _parse(cls: type[Any], text: str, path: str) -> tuple[Any, Positions]:
    try:
        loader = cls(text)
    except yaml.reader.ReaderError as exc:  # the Python reader checks every character at once
        at = exc.position
        raise ConfigError(
            f"YAML syntax: unacceptable character #x{exc.character:04x}: {exc.reason}",
            Location(path, text.count("\n", 0, at) + 1, at - text.rfind("\n", 0, at))) from None
    positions: Positions = {}
    try:
        node = loader.get_single_node()
        if node is None:
            raise ConfigError("empty document, expected a YAML mapping", Location(path, 1, 1))
        if not isinstance(loader, _Loader):  # which counts as it composes
            _check_graph(node, 0, {}, set(), [0])
        data = _convert(loader, node, (), path, positions)
    except _Refused as exc:
        raise ConfigError(str(exc.problem), _loc(path, exc.problem_mark)) from None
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


def _check_graph(node: yaml.Node, depth: int, done: dict[int, tuple[int, int]],
                 open_: set[int], added: list[int]) -> tuple[int, int]:
    """Return the expanded (size, depth) of a composed node; :class:`_Recompose` past a limit.

    The limits of :class:`_Loader`, on the node graph: a node met again (through an alias)
    adds its expanded size, memoised, so the walk is linear in the file; a node met again
    while it is open is a cycle.
    """
    key = id(node)
    if key in done:
        size, deep = done[key]
        added[0] += size
        if added[0] > ALIAS_NODE_LIMIT or depth + deep > DEPTH_LIMIT:
            raise _Recompose
        return size, deep
    if key in open_ or depth >= DEPTH_LIMIT:
        raise _Recompose
    size, deep = 1, 1
    if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)):
        open_.add(key)
        children = ([n for kv in node.value for n in kv] if isinstance(node, yaml.MappingNode)
                    else node.value)
        for child in children:
            s, d = _check_graph(child, depth + 1, done, open_, added)
            size, deep = size + s, max(deep, d + 1)
        open_.discard(key)
    done[key] = (size, deep)
    return size, deep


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
            key = (_construct(loader, key_node, path)
                   if isinstance(key_node, yaml.ScalarNode) else None)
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
    value = _construct(loader, node, path)
    if not isinstance(value, (str, int, float, bool, type(None))):  # !!binary, !!timestamp
        raise ConfigError(
            f"tag '{node.tag}' is not allowed; only plain YAML data is allowed (text, numbers, "
            "booleans, null, lists and mappings)", _loc(path, node.start_mark),
            ".".join(map(str, at)) or None)
    return value


def _construct(loader: Any, node: yaml.Node, path: str) -> Any:
    """Return a scalar's value (a too long integer or a lone surrogate is a ConfigError)."""
    try:
        value = loader.construct_object(node, deep=True)
    except (ValueError, KeyError, AttributeError, TypeError):
        # int() of more than sys.get_int_max_str_digits() digits, or an explicit tag on a value
        # it does not fit (!!int abc, !!bool x, !!timestamp x: PyYAML's constructors fail)
        n = len(str(node.value))
        msg = (f"integer of {n:,} characters; at most {sys.get_int_max_str_digits():,} digits"
               if n > sys.get_int_max_str_digits() else
               f"{str(node.value)[:40]!r} is not a valid {node.tag.rsplit(':', 1)[-1]}")
        raise ConfigError(msg, _loc(path, node.start_mark), None) from None
    if isinstance(value, str) and _SURROGATE.search(value):  # an escape such as "\ud800"
        raise ConfigError("a lone surrogate (\\ud800-\\udfff) is not a character; write the "
                          "character itself or its \\U escape", _loc(path, node.start_mark))
    return value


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
