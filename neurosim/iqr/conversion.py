"""The state of one conversion: where each element is, the notes, parameter values.

:class:`Conversion` holds what the readers of groups and connections share: the notes (a
comment next to the item and, for what is lost or changed, a line in the header), the element
positions for errors, IQR parameter strings validated against neurosim's parameter models
(clamped into neurosim's ranges when IQR accepted more) and the reading of lattice points.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

from pydantic import BaseModel, ValidationError

from ..errors import ConfigError, Location
from ..spec.commented import CommentedYaml, flow
from ..spec.load import validate_strict

__all__ = ["Conversion", "RawParam"]

#: (neurosim name, IQR name, value text, element) of one parameter, in file order
RawParam = tuple[str, str, str, ET.Element]


class _BadValue(ValueError):
    pass


def _coerce(text: str, field: Any) -> tuple[Any, str | None]:
    """Turn an XML attribute string into the Python type of a pydantic field (plus a note)."""
    ann = field.annotation
    t = text.strip()
    if ann is bool:
        if t.lower() in ("true", "1"):
            return True, None
        if t.lower() in ("false", "0"):
            return False, None
        # IQR's bool parameter is true only for "true"
        return False, f"'{text}' is not true/false; read as false"
    if get_origin(ann) is Literal:
        if t in get_args(ann):
            return t, None
        raise _BadValue(f"'{text}' is not one of {', '.join(map(str, get_args(ann)))}")
    try:
        f = float(t)
    except ValueError:
        raise _BadValue(f"'{text}' is not a number") from None
    if not math.isfinite(f):
        raise _BadValue(f"'{text}' is not a finite number")
    if ann is int:
        i = int(round(f))
        return i, (None if f == i else f"'{text}' is not an integer; rounded to {i}")
    return f, None


def _bounds(field: Any) -> tuple[float | None, float | None]:
    lo = hi = None
    for m in field.metadata:
        for attr in ("ge", "gt"):
            if getattr(m, attr, None) is not None:
                lo = getattr(m, attr)
        for attr in ("le", "lt"):
            if getattr(m, attr, None) is not None:
                hi = getattr(m, attr)
    return lo, hi


def _valid(model: Any, data: dict) -> bool:
    try:
        validate_strict(model, data)
    except ValidationError:
        return False
    return True


class Conversion:
    """One conversion: the source, its element positions, the notes collected on the way.

    The readers of groups and connections extend it; :class:`~.importer.Importer` is both.
    """

    def __init__(self, path: Path, shown: str):
        self.path = path
        self.shown = shown
        self.where: dict[ET.Element, tuple[int, int]] = {}
        self.yaml = CommentedYaml()
        self.losses: dict[str, list[str]] = {}  # message -> where (file order)
        self.group_names: dict[str, str] = {}  # IQR group id -> neurosim group name
        self.group_types: dict[str, str] = {}  # neurosim group name -> neurosim neuron type
        self.group_shapes: dict[str, list[int] | None] = {}  # [W, H]; None when sparse
        self.groups_taken: set[str] = set()
        self.n_groups = 0
        self.n_connections = 0


    def line(self, el: ET.Element | None) -> int:
        """Return the line of ``el`` in the file (0 if unknown)."""
        return self.where.get(el, (0, 0))[0] if el is not None else 0

    def note(self, el: ET.Element | None, path: tuple | None, msg: str, what: str = "",
             loss: bool = True) -> None:
        """Comment ``msg`` before ``path``; when ``loss``, list it in the header too."""
        if path is not None:
            self.yaml.comment(path, msg)
        if loss:
            line = self.line(el)
            at = f"{what} (line {line})" if what and line else what or (
                f"line {line}" if line else "")
            self.losses.setdefault(msg, []).append(at)

    def error(self, el: ET.Element | None, msg: str) -> ConfigError:
        """Return a ConfigError at the position of ``el``."""
        line, col = self.where.get(el, (0, 0)) if el is not None else (0, 0)
        return ConfigError(msg, Location(self.shown, line, col))

    def map_params(self, node: ET.Element, given: list[tuple[str, str | None, ET.Element]],
                   names: dict[str, str], model: type[BaseModel], ns_type: str, path: tuple,
                   what: str) -> list[RawParam]:
        """Map IQR parameters ``(iqr_name, text, node)`` to neurosim names of ``model``.

        Parameters without a value are noted and ignored; those the type does not have are
        listed in one note and dropped. Returns ``(name, iqr_name, text, node)`` tuples.
        """
        values: list[RawParam] = []
        dropped: list[str] = []
        for iqr_name, text, p in given:
            name = names.get(iqr_name)
            if text is None:
                self.note(p, path, f"parameter '{iqr_name}' has no value; ignored", what)
            elif name is None or name not in model.model_fields:
                dropped.append(f"{iqr_name}={text}")
            else:
                values.append((name, iqr_name, text, p))
        if dropped:
            self.note(node, path, f"parameters {ns_type} does not have: {', '.join(dropped)}; "
                      "dropped", what)
        return values

    def params(self, model: Any, raw: list[RawParam], path: tuple,
               what: str, prefix: str = "") -> dict:
        """Validate IQR parameter strings against a neurosim parameter model, clamping.

        ``raw`` holds (neurosim name, IQR name, value text, element) in file order; ``prefix``
        names the element in messages (e.g. ``ArbRect@``).
        """
        out: dict[str, Any] = {}
        for name, iqr_name, text, el in raw:
            iqr_name = prefix + iqr_name
            field = model.model_fields[name]
            try:
                value, msg = _coerce(text, field)
            except _BadValue as exc:
                self.note(el, path, f"{iqr_name}: {exc}; neurosim's default "
                          f"{flow(field.default)} is used", what)
                continue
            if msg:
                self.note(el, path, f"{iqr_name}: {msg}", what)
            if not _valid(model, {name: value}):
                lo, hi = _bounds(field)
                clamped = value
                if isinstance(value, int | float) and not isinstance(value, bool):
                    if lo is not None and clamped < lo:
                        clamped = lo
                    if hi is not None and clamped > hi:
                        clamped = hi
                    clamped = type(value)(clamped)
                if clamped != value and _valid(model, {name: clamped}):
                    rng = f"[{flow(lo) if lo is not None else '-inf'}, " \
                          f"{flow(hi) if hi is not None else 'inf'}]"
                    self.note(el, path, f"{iqr_name}={text} is outside neurosim's range {rng} "
                              f"(IQR does not check it on load); clamped to {flow(clamped)}",
                              what)
                    value = clamped
                else:
                    self.note(el, path, f"{iqr_name}={text} is not valid in neurosim; the "
                              f"default {flow(field.default)} is used", what)
                    continue
            out[name] = value
        return out

    def point(self, pt: ET.Element, path: tuple, what: str, kind: str,
              iqr_drops: bool = False) -> list[int] | None:
        """``[x, y]`` of a ``Point``, or None (with a note) when it cannot be used."""
        try:
            fx, fy = float(pt.get("x", "")), float(pt.get("y", ""))
        except ValueError:
            self.note(pt, path, f"{kind} (x={pt.get('x')!r}, y={pt.get('y')!r}) is not a "
                      "point; dropped", what)
            return None
        if not (fx.is_integer() and fy.is_integer()):
            self.note(pt, path, f"{kind} ({pt.get('x')}, {pt.get('y')}) is not on the "
                      "lattice; dropped", what)
            return None
        x, y = int(fx), int(fy)
        if x <= 0 or y <= 0:
            if iqr_drops:
                self.note(pt, path, f"{kind} ({x}, {y}) has x <= 0 or y <= 0; dropped, as "
                          "IQR's parser does", what, loss=False)
            else:
                self.note(pt, path, f"{kind} ({x}, {y}) has x <= 0 or y <= 0; dropped "
                          "(coordinates are 1-based; IQR would read outside the group)", what)
            return None
        return [x, y]
