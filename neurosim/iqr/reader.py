"""The XML reader: an IQR system file as an element tree with line numbers, and its values.

Besides the tree (:func:`parse_xml`) this holds the small readers of IQR's attribute texts
(sizes, booleans, module parameters) and of its names (made YAML-safe and unique).
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any
from xml.parsers import expat

from ..errors import ConfigError, Location
from ..spec.commented import RESERVED
from ..spec.yamlio import read_bytes

__all__ = ["first", "is_true", "kids", "natural", "note_text", "parse_xml", "positive_int",
           "safe_name", "unique"]


def parse_xml(path: Path, shown: str) -> tuple[ET.Element, dict[ET.Element, tuple[int, int]]]:
    """Parse ``path`` into an ElementTree, remembering where each element starts.

    ElementTree's parser does not report positions, so the tree is built from the expat
    events (the parser ElementTree itself uses). External entities and DTDs are not loaded.
    """
    raw = read_bytes(path, "an IQR system file", Location(shown))
    parser = expat.ParserCreate()
    parser.buffer_text = True  # one call per run of text, not one per line or entity
    where: dict[ET.Element, tuple[int, int]] = {}
    stack: list[ET.Element] = []
    texts: list[list[str]] = []  # the text of each open element, in pieces
    roots: list[ET.Element] = []

    def start(tag: str, attrib: dict[str, str]) -> None:
        el = ET.Element(tag, attrib)
        where[el] = (parser.CurrentLineNumber, parser.CurrentColumnNumber + 1)
        (stack[-1].append(el) if stack else roots.append(el))
        stack.append(el)
        texts.append([])

    def end(tag: str) -> None:
        pieces = texts.pop()
        if pieces:
            stack[-1].text = "".join(pieces)
        stack.pop()

    def text(data: str) -> None:
        # joined once at the end: adding each piece to a string was quadratic, and an
        # entity expanding to millions of pieces (a billion laughs) ran for minutes
        # before expat's amplification limit stopped it
        if texts:
            texts[-1].append(data)

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = text
    try:
        parser.Parse(raw, True)
    except expat.ExpatError as exc:
        raise ConfigError(
            f"not an IQR system file: XML syntax error: {expat.ErrorString(exc.code)}",
            Location(shown, exc.lineno, exc.offset + 1)) from None
    return roots[0], where


def kids(el: ET.Element | None, *tags: str) -> list[ET.Element]:
    """Return the children of ``el`` (those with one of ``tags``, if given); none for None."""
    if el is None:
        return []
    return [k for k in el if not tags or k.tag in tags]


def first(el: ET.Element | None, *tags: str) -> ET.Element | None:
    """Return the first child of ``el`` (with one of ``tags``, if given), or None."""
    found = kids(el, *tags)
    return found[0] if found else None


def note_text(el: ET.Element) -> str:
    """Return the text of the element's ``<Note>`` child, stripped ("" without one)."""
    n = first(el, "Note")
    return (n.text or "").strip() if n is not None else ""


_SAFE = re.compile(r"[^A-Za-z0-9_\-]+")


def safe_name(name: str, prefix: str) -> str:
    """Make an IQR name a YAML- and ``--set``-safe identifier (letters, digits, ``_``, ``-``)."""
    s = _SAFE.sub("_", name.replace("->", "_to_")).strip("_-")
    if not s:
        return prefix
    if not (s[0].isalpha() or s[0] == "_") or s.lower() in RESERVED:
        s = f"{prefix}_{s}"
    return s


def unique(name: str, taken: set[str]) -> str:
    """Return ``name``, or ``name_2``, ``name_3``, ... if taken; add the result to ``taken``."""
    out, k = name, 2
    while out in taken:
        out, k = f"{name}_{k}", k + 1
    taken.add(out)
    return out


def positive_int(text: str) -> tuple[int, bool]:
    """Read an IQR integer attribute as ``(value >= 1, whether the text was exactly it)``."""
    try:
        n = int(round(float(text)))
    except (ValueError, OverflowError):  # not a number, or inf (also "9" * 400)
        n = 0
    return max(n, 1), n >= 1 and str(n) == text.strip()


def is_true(text: str | None) -> bool:
    """Read an IQR boolean attribute: ``true`` or ``1`` (any case, spaces ignored)."""
    return (text or "").strip().lower() in ("true", "1")


def natural(text: str) -> Any:
    """Read a module parameter string as the value a reader expects (number, bool, string)."""
    t = text.strip()
    if t in ("true", "false"):
        return t == "true"
    if re.fullmatch(r"[-+]?\d+", t):
        return int(t)
    try:
        f = float(t)
    except ValueError:
        return text
    return f if math.isfinite(f) and re.fullmatch(r"[-+]?[\d.]+(e[-+]?\d+)?", t, re.I) else text

