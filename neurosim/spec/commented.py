"""YAML text with comments next to the items they explain (the importers' writer).

:func:`neurosim.spec.dump` writes plain data; a converted file (``neurosim import-iqr``) also
needs a comment before the item a note is about, so this writer is hand-written: block style
for the structure, flow style for short leaves, every line at most :data:`WIDTH` characters
where the values allow. What it writes reads back with :func:`neurosim.spec.yamlio.parse`.
"""

from __future__ import annotations

import json
import re
import textwrap
from typing import Any

__all__ = ["RESERVED", "WIDTH", "CommentedYaml", "comment_text", "flow", "scalar"]

#: The repository's line length.
WIDTH = 100

_PLAIN = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*\Z")
#: Words YAML 1.1 readers take for booleans or null: always quoted.
RESERVED = {"true", "false", "null", "yes", "no", "on", "off", "y", "n"}
# characters PyYAML's reader refuses anywhere in the stream, even inside quotes, plus those YAML
# reads as line breaks (NEL, LS, PS: folded into spaces inside quotes); written as \u escapes
_ESCAPE = re.compile(
    "[^\x09\x0a\x0d\x20-\x7e\xa0-\u2027\u202a-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")



def scalar(v: Any) -> str:
    """One YAML scalar: plain when that cannot be misread, else double-quoted."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    s = str(v)
    if _PLAIN.match(s) and s.lower() not in RESERVED:
        return s
    quoted = json.dumps(s, ensure_ascii=False)
    return _ESCAPE.sub(lambda m: f"\\u{ord(m.group()):04x}", quoted)


def flow(v: Any) -> str:
    """``v`` as a one-line YAML flow value."""
    if isinstance(v, dict):
        return "{" + ", ".join(f"{scalar(k)}: {flow(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(flow(x) for x in v) + "]"
    return scalar(v)


def comment_text(text: str) -> str:
    """``text`` as one line fit for a comment (whitespace collapsed, unsafe characters ``?``)."""
    return _ESCAPE.sub("?", " ".join(str(text).split()))


class CommentedYaml:
    """Plain data plus comments keyed by the path of the item they precede."""

    def __init__(self) -> None:
        self.comments: dict[tuple, list[str]] = {}
        self.blocks: dict[tuple, list[str]] = {}  # verbatim comment lines (already '#'-prefixed)
        self._parents: set[tuple] = set()  # paths with a comment below them, while rendering

    def comment(self, path: tuple, text: str) -> None:
        """Add ``text`` (wrapped to the line length) as a comment before the item at ``path``."""
        width = WIDTH - 2 * len(path) - 4
        self.comments.setdefault(path, []).extend(
            textwrap.wrap(comment_text(text), max(width, 40)) or [""])

    def block(self, path: tuple, lines: list[str]) -> None:
        """Add verbatim comment lines (already ``#``-prefixed) before the item at ``path``."""
        self.blocks.setdefault(path, []).extend(lines)

    def _below(self, path: tuple) -> bool:
        return path in self._parents

    @staticmethod
    def _forced(path: tuple) -> bool:
        # a system's structure (processes, groups, neurons, connections) is always block style
        if not path:
            return True
        if path[0] == "processes":
            return len(path) <= 4
        if path[0] == "connections":
            return len(path) <= 2
        return False

    def _pre(self, out: list[str], indent: int, path: tuple) -> None:
        pad = " " * indent
        for c in self.comments.get(path, ()):
            out.append(f"{pad}# {c}".rstrip())
        for c in self.blocks.get(path, ()):
            out.append(f"{pad}{c}".rstrip())

    def render(self, data: dict, indent: int = 0, path: tuple = ()) -> list[str]:
        """Return the lines of the mapping ``data``, indented, its items under ``path``."""
        # once per rendering (comments may be removed before it): scanning every comment for
        # every value was quadratic, minutes for an IQR file of a thousand processes
        self._parents = {k[:i] for k in (*self.comments, *self.blocks) for i in range(len(k))}
        out: list[str] = []
        self._mapping(data, indent, path, out)
        return out

    def _mapping(self, d: dict, indent: int, path: tuple, out: list[str]) -> None:
        for k, v in d.items():
            p = path + (k,)
            self._pre(out, indent, p)
            self._value(" " * indent + scalar(k) + ":", v, indent, p, out)

    def _value(self, head: str, v: Any, indent: int, path: tuple, out: list[str]) -> None:
        container = isinstance(v, dict | list)
        one_line = flow(v)
        if (not container or not v
                or (not self._forced(path) and not self._below(path)
                    and len(head) + 1 + len(one_line) <= WIDTH)):
            out.append(f"{head} {one_line}")
        elif isinstance(v, dict):
            out.append(head)
            self._mapping(v, indent + 2, path, out)
        elif not self._below(path) and all(
                not isinstance(x, dict) and len(flow(x)) < WIDTH // 2 for x in v):
            out.extend(_wrapped(head, v, indent))
        else:
            out.append(head)
            self._sequence(v, indent + 2, path, out)

    def _sequence(self, items: list, indent: int, path: tuple, out: list[str]) -> None:
        pad = " " * indent
        for i, v in enumerate(items):
            p = path + (i,)
            self._pre(out, indent, p)
            if isinstance(v, dict) and v and (self._forced(p) or self._below(p)
                                              or len(pad) + 2 + len(flow(v)) > WIDTH):
                sub: list[str] = []
                self._mapping(v, indent + 2, p, sub)
                first = next(j for j, s in enumerate(sub) if not s.lstrip().startswith("#"))
                sub[first] = pad + "- " + sub[first][indent + 2:]
                out.extend(sub)
            else:
                self._value(pad + "-", v, indent, p, out)


def _wrapped(head: str, items: list, indent: int) -> list[str]:
    """Break a long flow sequence over several lines (continuations indented)."""
    cont = " " * (indent + 4)
    lines: list[str] = []
    cur = head + " ["
    for i, it in enumerate(items):
        s = flow(it) + ("," if i < len(items) - 1 else "]")
        if cur.endswith("["):
            cur += s
        elif len(cur) + 1 + len(s) > WIDTH:
            lines.append(cur)
            cur = cont + s
        else:
            cur += " " + s
    lines.append(cur)
    return lines
