"""Mutated system files for tests/test_fuzz.py: the shipped systems, broken in every way we know.

A case copies ``systems/`` (each file with its includes), mutates one file, either as data
(a key deleted or renamed, a value of another type, an extreme or non-finite number, deep
nesting, a huge list, unicode, a YAML tag) and written back, or as text (truncated, a byte
flipped or inserted, a line deleted, doubled or re-indented), or both, and names the system to
validate: the file itself or the smallest shipped system that includes it.
"""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path
from typing import Any

import yaml
from hypothesis import strategies as st

from neurosim.spec.yamlio import parse

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = ROOT / "systems"

SPECIAL_NUMBERS: list[Any] = [1e308, -1e308, -1, 0, -0.0, math.nan, math.inf, -math.inf,
                              2**63, -(2**63) - 1, 2**64, 10**13, 5e-324, 1e-308, 0.5, 1, 2, 3]
UNICODE = ["\u202eevil\u202c", "שלום", "مرحبا", "\x00", "a\x00b", "\ud800", "x\udfff", "🐜",
           "\ufeffname", "e\u0301", "a\u200db", "a\u2028b", "a\x85b", "", " ", "名前", "-", "~",
           "null", ".nan", "*", "&a", "!!python/object:os.system", "a" * 20000, "x.y",
           "processes", "{}", "[", "ring", "\t", "a\nb", "\U0010ffff", "\x7f", "\x1b[31m"]
#: values written as YAML source text (tags, scalars the resolvers treat specially)
RAW_VALUES = ["!!binary aGVsbG8=", "2001-12-14", "2001-12-14 21:59:43.10 -5",
              "!!timestamp 2001-12-14", "!!set {a, b}", "!!omap [a: 1, b: 2]", "!!pairs [a: 1]",
              "!!int 0x1F", "0x1F", "0o17", "1_000", "1:20", "=", "!!str 3", "!!float 1",
              "!!null ''", "!custom 1", "!!map {a: 1}",
              "!!seq [1]", "<<: {a: 1}", "{<<: [1]}", "? [1, 2]\n  : 3", '"\\0"', '"\\ud800"',
              '"\\U0010FFFF"', "|\n  text", ">-\n  text", "[.inf, -.inf, .nan]", "0b101", "+1",
              ".5", "1.", "1e400", "-1e400", "9" * 400, "0." + "0" * 400 + "1"]
KEYS = ["", "<<", "include", "type", "name", "1", "1e3", "true", "null", "~", "shape",
        "neuron", "x" * 300, *UNICODE[:12]]
INSERTS = [b"\t", b"\x00", b"\xff", b"\xfe\xff", b": ", b"- ", b"{", b"[", b"]", b"}", b"&a ",
           b"*a", b"*nope", b"!!binary ", b"!!timestamp ", b"\r", b"\r\n", b"\xef\xbb\xbf",
           b"%YAML 1.1\n---\n", b"---\n", b"...\n", b"? ", b"|", b">", b"#", b"'", b'"', b"\\",
           b"\xe2\x80\xae", b"\xed\xa0\x80", b"\xc3", b"~", b",", b"%", b"@", b"`", b"\n  \n"]


def _is_system(data: Any) -> bool:
    return isinstance(data, dict) and "neurosim" in data


@cache
def sources() -> dict[str, bytes]:
    """Every shipped system file (relative to ``systems/``) -> its bytes, read once.

    Hypothesis replays a case by its choices, so the files must not change during a run.
    """
    return {str(f.relative_to(SYSTEMS)): f.read_bytes() for f in sorted(SYSTEMS.rglob("*.yaml"))}


@cache
def shipped() -> dict[str, tuple[str, ...]]:
    """Every shipped system file -> its include closure (itself first)."""
    direct: dict[str, list[str]] = {}
    for name, raw in sources().items():
        f = SYSTEMS / name
        data, _ = parse(raw.decode(), str(f))
        inc = data.get("include", [])
        inc = [inc] if isinstance(inc, str) else inc
        direct[str(f.relative_to(SYSTEMS))] = [
            str((f.parent / i).resolve().relative_to(SYSTEMS)) for i in inc]

    def closure(name: str) -> tuple[str, ...]:
        seen = [name]
        for i in direct[name]:
            seen += [x for x in closure(i) if x not in seen]
        return tuple(seen)

    return {name: closure(name) for name in direct}


@cache
def entries() -> dict[str, str]:
    """Every shipped file -> the system to validate when it is mutated (the smallest holder)."""
    systems = [n for n in shipped() if _is_system(parse(sources()[n].decode(), n)[0])]
    return {name: min((s for s in systems if name in shipped()[s]),
                      key=lambda s: (len(shipped()[s]), s))
            for name in shipped()}


def _paths(data: Any, at: tuple = ()) -> list[tuple]:
    """Every key path in ``data`` (mapping keys and list indices), parents before children."""
    out: list[tuple] = []
    items = (data.items() if isinstance(data, dict) else
             enumerate(data) if isinstance(data, list) else [])
    for k, v in items:
        out.append(at + (k,))
        out += _paths(v, at + (k,))
    return out


def _scalars() -> st.SearchStrategy[Any]:
    return st.one_of(st.none(), st.booleans(), st.integers(), st.sampled_from(SPECIAL_NUMBERS),
                     st.floats(), st.text(max_size=12), st.sampled_from(UNICODE))


def value_of(kind: str) -> st.SearchStrategy[Any]:
    """A value of one YAML type (``str``, ``int``, ``float``, ``list``, ``dict``, ...)."""
    return {
        "str": st.one_of(st.text(max_size=20), st.sampled_from(UNICODE)),
        "int": st.one_of(st.integers(), st.sampled_from([n for n in SPECIAL_NUMBERS
                                                          if isinstance(n, int)])),
        "float": st.one_of(st.floats(), st.sampled_from([float(n) for n in SPECIAL_NUMBERS
                                                          if abs(n) < 2**63])),
        "list": st.lists(_scalars(), max_size=6),
        "dict": st.dictionaries(st.one_of(st.text(max_size=8), st.sampled_from(KEYS)),
                                _scalars(), max_size=4),
        "null": st.none(),
        "bool": st.booleans(),
    }[kind]


class Raw(str):
    """A value written into the YAML text as it is (a placeholder while the data is dumped)."""


def _raw_value(draw: Any) -> Raw:
    kind = draw(st.sampled_from(["yaml", "nest", "huge"]))
    if kind == "yaml":
        return Raw(draw(st.sampled_from(RAW_VALUES)))
    n = draw(st.sampled_from([100, 1000, 30_000]))
    if kind == "nest":  # deep nesting, as flow collections (the dumper itself would recurse)
        return Raw(draw(st.sampled_from(["[" * n + "1" + "]" * n, "{a: " * n + "1" + "}" * n])))
    item = draw(st.sampled_from(["0", "1.5", "x", "[1, 2]", "{type: fixed}", ".nan"]))
    return Raw("[" + ", ".join([item] * n) + "]")


def _get(data: Any, path: tuple) -> Any:
    for k in path:
        data = data[k]
    return data


def mutate_data(draw: Any, data: Any) -> None:
    """Apply one data mutation to ``data`` in place."""
    paths = _paths(data)
    if not paths:
        return
    path = draw(st.sampled_from(paths))
    parent, key = _get(data, path[:-1]), path[-1]
    op = draw(st.sampled_from(["delete", "rename", "type", "number", "unicode", "raw", "double"]))
    if op == "delete":
        del parent[key]
    elif op == "rename" and isinstance(parent, dict):
        new = draw(st.one_of(st.sampled_from(KEYS), st.text(min_size=1, max_size=10),
                             st.just(key + "_"), st.just(key.upper()), st.just(key[:-1])))
        parent[new] = parent.pop(key)
    elif op == "double" and isinstance(parent, list):
        parent.insert(key, parent[key])
    elif op == "double" and isinstance(parent, dict):
        parent[key] = [parent[key], parent[key]]
    elif op == "number":
        parent[key] = draw(st.sampled_from(SPECIAL_NUMBERS))
    elif op == "unicode":
        parent[key] = draw(st.sampled_from(UNICODE))
    elif op == "raw":
        parent[key] = _raw_value(draw)
    else:
        kind = draw(st.sampled_from(["str", "int", "float", "list", "dict", "null", "bool"]))
        parent[key] = draw(value_of(kind))


def dump(draw: Any, data: Any) -> bytes:
    """Write mutated data as YAML bytes (block or flow style), the raw values spliced in."""
    raws: list[Raw] = []

    def hide(x: Any) -> Any:
        if isinstance(x, Raw):
            raws.append(x)
            return f"RAW{len(raws) - 1}RAW"
        if isinstance(x, dict):
            return {k: hide(v) for k, v in x.items()}
        if isinstance(x, list):
            return [hide(v) for v in x]
        return x

    text = yaml.safe_dump(hide(data), allow_unicode=draw(st.booleans()), sort_keys=False,
                          default_flow_style=draw(st.sampled_from([False, None])), width=4096)
    for i, raw in enumerate(raws):  # a multi-line raw value needs a line of its own
        text = text.replace(f"RAW{i}RAW", raw if "\n" not in raw else "\n  " + raw.replace(
            "\n", "\n  "))
    return text.encode("utf-8", "surrogatepass")


def edit_bytes(draw: Any, raw: bytes, op: str, inserts: list[bytes]) -> bytes:
    """Apply ``op`` (truncate, flip or insert one of ``inserts``) at a drawn byte of ``raw``."""
    at = draw(st.integers(0, max(len(raw) - 1, 0)))
    if op == "truncate":
        return raw[:at]
    if op == "flip" and raw:
        return raw[:at] + bytes([raw[at] ^ draw(st.integers(1, 255))]) + raw[at + 1:]
    return raw[:at] + draw(st.sampled_from(inserts)) + raw[at:]


def mutate_text(draw: Any, raw: bytes) -> bytes:
    """Apply one text mutation to the bytes of a file."""
    op = draw(st.sampled_from(["truncate", "flip", "insert", "delete_line", "double_line",
                               "indent"]))
    if op in ("truncate", "flip", "insert"):
        return edit_bytes(draw, raw, op, INSERTS)
    lines = raw.split(b"\n")
    i = draw(st.integers(0, len(lines) - 1))
    if op == "delete_line":
        del lines[i]
    elif op == "double_line":
        lines.insert(i, lines[i])
    else:
        n = draw(st.integers(-4, 4))
        lines[i] = b" " * n + lines[i] if n > 0 else lines[i][-n:]
    return b"\n".join(lines)


def override(draw: Any, data: Any) -> str:
    """A ``--set KEY=VALUE`` for a key of ``data`` (a connection by its name), often mangled."""
    paths = _paths(data) or [("seed",)]
    path = list(draw(st.sampled_from(paths)))
    if len(path) > 1 and path[0] == "connections" and isinstance(path[1], int):
        path[1] = data["connections"][path[1]].get("name", path[1])  # its index is the file's
    parts = [str(p) for p in path]
    how = draw(st.sampled_from(["as is", "as is", "junk", "empty", "index"]))
    if how == "junk":
        parts.insert(draw(st.integers(0, len(parts))), draw(st.sampled_from(KEYS)) or "x")
    elif how == "empty":
        parts.insert(draw(st.integers(0, len(parts))), "")
    elif how == "index":
        parts.append(draw(st.sampled_from(["0", "-1", "999", "-999", "9" * 30])))
    value = draw(st.one_of(st.sampled_from(RAW_VALUES), _scalars().map(
        lambda v: yaml.safe_dump(v, default_flow_style=True).removesuffix("\n...\n").strip())))
    return f"{'.'.join(parts)}={value}"


def spec_case(draw: Any, where: Path) -> tuple[Path, list[Path], list[str]]:
    """Write one mutated copy of ``systems/`` under ``where``.

    Returns
    -------
    entry : Path
        The system file to validate, relative to ``where``.
    files : list of Path
        Its files (the entry and its includes), absolute.
    sets : list of str
        ``--set`` options for the command line (often none).
    """
    # half the cases on the systems of one file (fast), half on the ant's (a second or so)
    small = sorted(n for n in shipped() if len(shipped()[entries()[n]]) == 1)
    name = draw(st.sampled_from(draw(st.sampled_from(
        [small, sorted(set(shipped()) - set(small))]))))
    entry = entries()[name]
    files = [where / "systems" / f for f in shipped()[entry]]
    for f in files:
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_bytes(sources()[str(f.relative_to(where / "systems"))])
    target = where / "systems" / name
    raw = sources()[name]
    how = draw(st.sampled_from(["data", "text", "both"]))
    if how != "text":
        data, _ = parse(raw.decode(), str(target))
        for _ in range(draw(st.integers(1, 3))):
            mutate_data(draw, data)
        raw = dump(draw, data)
    if how != "data":
        for _ in range(draw(st.integers(1, 3))):
            raw = mutate_text(draw, raw)
    target.write_bytes(raw)
    sets: list[str] = []
    for _ in range(draw(st.sampled_from([0, 0, 1, 2]))):
        sets += ["--set", override(draw, parse(sources()[name].decode(), name)[0])]
    return Path("systems") / entry, files, sets
