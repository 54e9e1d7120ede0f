"""Import IQR system files (``.iqr``) as neurosim YAML: ``neurosim import-iqr FILE.iqr``.

An IQR system file (``reference/iqr.md`` §1, DTD ``iqrSystem.dtd``) is read as tolerantly as
IQR itself reads it and written as a neurosim system (DESIGN §4, README "Writing a system").
The result carries a header comment naming the source file and listing everything that could
not be carried over; the details are repeated as comments next to the affected items.

Mapping (IQR → neurosim)
------------------------
=========================================  ========================================================
IQR                                        neurosim
=========================================  ========================================================
``System@name``, ``Note``                  ``name``, ``doc``
``System@cylesPerSecond`` (sic) > 0        ``dt: 1/cps`` plus a comment (0: no ``dt``, a comment)
``Process@name`` + ``Group*``              ``processes: {NAME: {groups: ...}}``
``Module`` (hardware/video I/O)            a commented-out ``module:`` block (type, params,
                                           inputs ← InputFromGroup, outputs ← OutputToGroup XRefs)
``Group@name``; ids in references          group name (made unique and YAML-safe); ids → names
``TopologyRect hcount vcount``             ``shape: [hcount, vcount]``
``cylinderVert`` / ``cylinderHor``         ``topology: {type: rect, wrap_x / wrap_y: true}``
``TopologySparse Point*``                  ``topology: {type: sparse, points: [[x, y], ...]}``
                                           (sites with x <= 0 or y <= 0 dropped, as IQR)
``TopologyHex`` (disabled in IQR)          a rectangle of the same size + a comment
``neuronLinearThreshold``                  ``linear_threshold``
``neuronIntegrateFire``                    ``integrate_fire``
``neuronRandomSpike``                      ``random_spike``
``neuronSigmoid``                          ``sigmoid``
``neuronPyramidApicalShunt``               ``pyramidal_apical_shunt``
unknown (user-defined) neuron type         ``linear_threshold`` + a WARNING comment
``excGain inhGain vmPrs clipVm``           ``exc_gain inh_gain persistence clip``
``vmMin vmMax probability threshold``      ``vm_min vm_max probability threshold``
``spkAmpl vmReset midpoint slope``         ``spike_amplitude reset midpoint slope``
``Connection@type``                        ``kind`` (anything but inhibitory/modulatory:
                                           excitatory, as IQR)
``PatternMapped@type`` + 2× All/Region     ``pattern: {type: mapped, mode, source, target}``
``PatternForeach`` All/Region/List         ``pattern: {type: foreach, source, target}``
                                           (``all``, ``{region: [x, y, w, h]}``, ``{points: ...}``)
``PatternTuples Tuple*``                   ``pattern: {type: tuples, tuples: [{source, target}]}``
``ArbRect``/``ArbEllipse`` w h             ``rect``/``ellipse`` ``width height``
``Arb*Window`` inner*/outer*               ``rect_window``/``ellipse_window`` ``inner_width ...``
``ArbRandom count``, ``ArbAll``            ``random count``, ``all``
``direction``, ``init..._probability``     ``direction``, ``initialization_probability``
``FunUniform value``                       ``uniform value``
``FunLinear min max``                      ``linear min max``
``FunGaussian min max sigma``              ``gaussian min max sigma``
``FunBlock min max width``                 ``block min max width`` (``height`` is unused by IQR)
``FunRandom max`` (not ``probability``)    ``random max``
missing ``AttenuationFunction``            ``attenuation: {type: uniform, value: 0.0}``
``FunKernel`` (not implemented in IQR)     ``uniform 0`` + a comment
``synapseFixedWeight``                     ``fixed weight``
``synapseUniformFixedWeight``              ``fixed weight``
``synapseHebbian lrate``                   ``hebbian learning_rate`` (IQR's ``decay`` is ignored
                                           by IQR: a comment, so the dynamics stay IQR's)
``XRefHolder Freedback`` (sic)             ``feedback: {postact: act}`` (``apicalShunt`` →
                                           ``apical_shunt``)
``synapseApicalShunt``                     ``apical_shunt``
``synapseTest``, unknown synapse           ``fixed`` (weight kept) + a comment
=========================================  ========================================================

Values IQR accepts but neurosim's real ranges reject are clamped into range, with a comment;
values that are not numbers are dropped (the default applies), with a comment. Diagram layout,
colours, the hostname/port relics, ``syncPlots`` and the remote-control port are dropped.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Literal, get_args, get_origin
from xml.parsers import expat

from pydantic import ValidationError

from .errors import ConfigError, Location
from .types.registry import ARBORIZATIONS, FUNCTIONS, NEURONS, SYNAPSES

__all__ = ["add_parser", "cmd_import", "convert"]

# --------------------------------------------------------------------------------------------
# mapping tables
# --------------------------------------------------------------------------------------------

NEURON_TYPES = {
    "neuronLinearThreshold": "linear_threshold",
    "neuronIntegrateFire": "integrate_fire",
    "neuronRandomSpike": "random_spike",
    "neuronSigmoid": "sigmoid",
    "neuronPyramidApicalShunt": "pyramidal_apical_shunt",
}

NEURON_PARAMS = {
    "excGain": "exc_gain",
    "inhGain": "inh_gain",
    "vmPrs": "persistence",
    "clipVm": "clip",
    "vmMin": "vm_min",
    "vmMax": "vm_max",
    "probability": "probability",
    "threshold": "threshold",
    "spkAmpl": "spike_amplitude",
    "vmReset": "reset",
    "midpoint": "midpoint",
    "slope": "slope",
}

SYNAPSE_TYPES = {
    "synapseFixedWeight": "fixed",
    "synapseUniformFixedWeight": "fixed",
    "synapseHebbian": "hebbian",
    "synapseApicalShunt": "apical_shunt",
}

SYNAPSE_PARAMS = {"weight": "weight", "lrate": "learning_rate"}

#: IQR synapse feedback input → neurosim feedback input (None: unused by IQR, dropped)
FEEDBACK_INPUTS = {"postact": "postact", "apicalShunt": "apical_shunt", "apicalFeedback": None}

#: IQR neuron state names → neurosim state names
STATE_NAMES = {"act": "act", "vm": "vm", "shunt": "shunt", "backprop": "backprop",
               "excIn": "exc_in", "inhIn": "inh_in", "modIn": "mod_in"}

ARBORIZATION_TYPES = {
    "ArbRect": ("rect", {"width": "width", "height": "height"}),
    "ArbEllipse": ("ellipse", {"width": "width", "height": "height"}),
    "ArbRectWindow": ("rect_window", {"innerwidth": "inner_width",
                                      "innerheight": "inner_height",
                                      "outerwidth": "outer_width",
                                      "outerheight": "outer_height"}),
    "ArbEllipseWindow": ("ellipse_window", {"innerwidth": "inner_width",
                                            "innerheight": "inner_height",
                                            "outerwidth": "outer_width",
                                            "outerheight": "outer_height"}),
    "ArbRandom": ("random", {"count": "count"}),
    "ArbAll": ("all", {}),
}
_ARB_COMMON = {"direction": "direction", "initialization_probability": "initialization_probability"}

FUNCTION_TYPES = {
    "FunUniform": ("uniform", {"value": "value"}),
    "FunLinear": ("linear", {"min": "min", "max": "max"}),
    "FunGaussian": ("gaussian", {"min": "min", "max": "max", "sigma": "sigma"}),
    "FunBlock": ("block", {"min": "min", "max": "max", "width": "width"}),
    "FunRandom": ("random", {"max": "max"}),
}

KINDS = ("excitatory", "inhibitory", "modulatory")

_WIDTH = 100  # the repository's line length


# --------------------------------------------------------------------------------------------
# YAML text output (hand-written so that comments can sit next to the items they explain)
# --------------------------------------------------------------------------------------------

_PLAIN = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*\Z")
_RESERVED = {"true", "false", "null", "yes", "no", "on", "off", "y", "n"}
# characters PyYAML's reader refuses anywhere in the stream, even inside quotes, plus those YAML
# reads as line breaks (NEL, LS, PS: folded into spaces inside quotes); written as \u escapes
_ESCAPE = re.compile(
    "[^\x09\x0a\x0d\x20-\x7e\xa0-\u2027\u202a-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def _scalar(v: Any) -> str:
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
    if _PLAIN.match(s) and s.lower() not in _RESERVED:
        return s
    quoted = json.dumps(s, ensure_ascii=False)
    return _ESCAPE.sub(lambda m: f"\\u{ord(m.group()):04x}", quoted)


def _flow(v: Any) -> str:
    """``v`` as a one-line YAML flow value."""
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_scalar(k)}: {_flow(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(_flow(x) for x in v) + "]"
    return _scalar(v)


def _comment_text(text: str) -> str:
    return _ESCAPE.sub("?", " ".join(str(text).split()))


class _Yaml:
    """Plain data plus comments keyed by the path of the item they precede."""

    def __init__(self) -> None:
        self.comments: dict[tuple, list[str]] = {}
        self.blocks: dict[tuple, list[str]] = {}  # verbatim comment lines (already '#'-prefixed)

    def comment(self, path: tuple, text: str) -> None:
        width = _WIDTH - 2 * len(path) - 4
        self.comments.setdefault(path, []).extend(
            textwrap.wrap(_comment_text(text), max(width, 40)) or [""])

    def block(self, path: tuple, lines: list[str]) -> None:
        self.blocks.setdefault(path, []).extend(lines)

    def _below(self, path: tuple) -> bool:
        n = len(path)
        return any(len(k) > n and k[:n] == path for k in (*self.comments, *self.blocks))

    @staticmethod
    def _forced(path: tuple) -> bool:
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

    def render(self, data: dict) -> list[str]:
        out: list[str] = []
        self._mapping(data, 0, (), out)
        return out

    def _mapping(self, d: dict, indent: int, path: tuple, out: list[str]) -> None:
        for k, v in d.items():
            p = path + (k,)
            self._pre(out, indent, p)
            self._value(" " * indent + _scalar(k) + ":", v, indent, p, out)

    def _value(self, head: str, v: Any, indent: int, path: tuple, out: list[str]) -> None:
        container = isinstance(v, dict | list)
        flow = _flow(v)
        if (not container or not v
                or (not self._forced(path) and not self._below(path)
                    and len(head) + 1 + len(flow) <= _WIDTH)):
            out.append(f"{head} {flow}")
        elif isinstance(v, dict):
            out.append(head)
            self._mapping(v, indent + 2, path, out)
        elif not self._below(path) and all(
                not isinstance(x, dict) and len(_flow(x)) < _WIDTH // 2 for x in v):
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
                                              or len(pad) + 2 + len(_flow(v)) > _WIDTH):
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
        s = _flow(it) + ("," if i < len(items) - 1 else "]")
        if cur.endswith("["):
            cur += s
        elif len(cur) + 1 + len(s) > _WIDTH:
            lines.append(cur)
            cur = cont + s
        else:
            cur += " " + s
    lines.append(cur)
    return lines


# --------------------------------------------------------------------------------------------
# XML input with line numbers
# --------------------------------------------------------------------------------------------


def _parse_xml(path: Path, shown: str) -> tuple[ET.Element, dict[ET.Element, tuple[int, int]]]:
    """Parse ``path`` into an ElementTree, remembering where each element starts.

    ElementTree's parser does not report positions, so the tree is built from the expat
    events (the parser ElementTree itself uses). External entities and DTDs are not loaded.
    """
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"file not found: {shown}", Location(shown)) from None
    except IsADirectoryError:
        raise ConfigError(f"is a directory, not an IQR system file: {shown}",
                          Location(shown)) from None
    except OSError as exc:
        raise ConfigError(f"cannot read {shown}: {exc.strerror}", Location(shown)) from None
    parser = expat.ParserCreate()
    where: dict[ET.Element, tuple[int, int]] = {}
    stack: list[ET.Element] = []
    roots: list[ET.Element] = []

    def start(tag: str, attrib: dict[str, str]) -> None:
        el = ET.Element(tag, attrib)
        where[el] = (parser.CurrentLineNumber, parser.CurrentColumnNumber + 1)
        (stack[-1].append(el) if stack else roots.append(el))
        stack.append(el)

    def end(tag: str) -> None:
        stack.pop()

    def text(data: str) -> None:
        if stack:
            el = stack[-1]
            el.text = (el.text or "") + data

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


def _kids(el: ET.Element | None, *tags: str) -> list[ET.Element]:
    if el is None:
        return []
    return [k for k in el if not tags or k.tag in tags]


def _first(el: ET.Element | None, *tags: str) -> ET.Element | None:
    kids = _kids(el, *tags)
    return kids[0] if kids else None


def _note_text(el: ET.Element) -> str:
    n = _first(el, "Note")
    return (n.text or "").strip() if n is not None else ""


_SAFE = re.compile(r"[^A-Za-z0-9_\-]+")


def _safe_name(name: str, prefix: str) -> str:
    """Make an IQR name a YAML- and ``--set``-safe identifier (letters, digits, ``_``, ``-``)."""
    s = _SAFE.sub("_", name.replace("->", "_to_")).strip("_-")
    if not s:
        return prefix
    if not (s[0].isalpha() or s[0] == "_") or s.lower() in _RESERVED:
        s = f"{prefix}_{s}"
    return s


def _unique(name: str, taken: set[str]) -> str:
    out, k = name, 2
    while out in taken:
        out, k = f"{name}_{k}", k + 1
    taken.add(out)
    return out


# --------------------------------------------------------------------------------------------
# parameter values
# --------------------------------------------------------------------------------------------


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
        model.model_validate_json(json.dumps(data), strict=True)
    except ValidationError:
        return False
    return True


# --------------------------------------------------------------------------------------------
# the importer
# --------------------------------------------------------------------------------------------


class _Importer:
    """One conversion: the source, its element positions, the notes collected on the way."""

    def __init__(self, path: Path, shown: str):
        self.path = path
        self.shown = shown
        self.where: dict[ET.Element, tuple[int, int]] = {}
        self.yaml = _Yaml()
        self.losses: dict[str, list[str]] = {}  # message -> where (file order)
        self.group_names: dict[str, str] = {}  # IQR group id -> neurosim group name
        self.group_types: dict[str, str] = {}  # neurosim group name -> neurosim neuron type
        self.group_shapes: dict[str, list[int] | None] = {}  # [W, H]; None when sparse
        self.groups_taken: set[str] = set()
        self.n_groups = 0
        self.n_connections = 0

    # -- notes ---------------------------------------------------------------------------

    def line(self, el: ET.Element | None) -> int:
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
        line, col = self.where.get(el, (0, 0)) if el is not None else (0, 0)
        return ConfigError(msg, Location(self.shown, line, col))

    # -- parameters ----------------------------------------------------------------------

    def map_params(self, node, given, names, model, ns_type, path, what):
        """Map IQR parameters ``(iqr_name, text, node)`` to neurosim names of ``model``.

        Parameters without a value are noted and ignored; those the type does not have are
        listed in one note and dropped. Returns ``(name, iqr_name, text, node)`` tuples.
        """
        values, dropped = [], []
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

    def params(self, model: Any, raw: list[tuple[str, str, str, ET.Element]], path: tuple,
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
                          f"{_flow(field.default)} is used", what)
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
                    rng = f"[{_flow(lo) if lo is not None else '-inf'}, " \
                          f"{_flow(hi) if hi is not None else 'inf'}]"
                    self.note(el, path, f"{iqr_name}={text} is outside neurosim's range {rng} "
                              f"(IQR does not check it on load); clamped to {_flow(clamped)}",
                              what)
                    value = clamped
                else:
                    self.note(el, path, f"{iqr_name}={text} is not valid in neurosim; the "
                              f"default {_flow(field.default)} is used", what)
                    continue
            out[name] = value
        return out

    # -- system --------------------------------------------------------------------------

    def convert(self) -> str:
        root, self.where = _parse_xml(self.path, self.shown)
        if root.tag != "System":
            hint = (" (an IQR AER connectivity export, not a system)"
                    if root.tag == "AERExportSystem" else "")
            raise self.error(root, f"not an IQR system file: the root element is <{root.tag}>, "
                             f"expected <System>{hint}")
        data: dict[str, Any] = {"neurosim": 1, "name": root.get("name") or self.path.stem}
        if _note_text(root):
            data["doc"] = _note_text(root)
        self.cycles(root, data)
        processes = _kids(root, "Process")
        for el in _kids(root):
            if el.tag not in ("Process", "Connection", "Note"):
                self.note(el, None, f"element <{el.tag}> is not part of an IQR system file; "
                          "ignored")
        # name every group first: connections and module XRefs refer to groups by id
        names = [self.name_groups(p) for p in processes]
        data["processes"] = {}
        taken: set[str] = set()
        for p, gnames in zip(processes, names, strict=True):
            pname = _unique(_safe_name(p.get("name") or "process", "process"), taken)
            data["processes"][pname] = self.process(p, pname, gnames)
        data["connections"] = []
        ctaken: set[str] = set()
        for c in _kids(root, "Connection"):
            conn = self.connection(c, len(data["connections"]), ctaken)
            if conn is not None:
                data["connections"].append(conn)
        self.n_connections = len(data["connections"])
        return "\n".join(self.header(root) + self.yaml.render(data)) + "\n"

    def cycles(self, root: ET.Element, data: dict) -> None:
        attr = "cylesPerSecond" if "cylesPerSecond" in root.attrib else "cyclesPerSecond"
        text = root.get(attr)
        if text is None:
            return
        try:
            cps = float(text)
        except ValueError:
            self.note(root, ("processes",), f"{attr}='{text}' is not a number; neurosim's "
                      "default dt is used", "system")
            return
        if math.isfinite(cps) and cps > 0:
            data["dt"] = 1.0 / cps
            self.note(root, ("dt",), f"IQR {attr}={text}: IQR paced the simulation at {text} "
                      f"ticks per second of wall time; here dt = 1/{text} s per tick, and "
                      "nothing is paced", loss=False)
        else:
            self.note(root, ("processes",), f"IQR {attr}={text}: run as fast as possible "
                      "(no pacing); neurosim's default dt applies", loss=False)

    def header(self, root: ET.Element) -> list[str]:
        info = ", ".join(f"{k} {_comment_text(root.get(k))}" for k in ("author", "date", "id")
                         if (root.get(k) or "").strip())
        lines = [f"# Imported by `neurosim import-iqr` from the IQR system file {self.shown}",
                 f"# IQR system {json.dumps(_comment_text(root.get('name') or ''))}"
                 + (f" ({info})" if info else "") + ".", "#"]
        if self.losses:
            lines.append("# Not carried over or changed (details in the comments below):")
            for msg, places in self.losses.items():
                places = [p for p in places if p]
                if places:
                    msg = f"{', '.join(places)}: {msg}"
                wrapped = textwrap.wrap(_comment_text(msg), _WIDTH - 6) or [""]
                lines.append(f"#   - {wrapped[0]}")
                lines.extend(f"#     {w}" for w in wrapped[1:])
        else:
            lines.append("# Everything in the file was carried over.")
        lines += [
            "#",
            "# Always dropped, as they mean nothing here: the diagram layout (DiagramIcon,",
            "# DiagramLine), colours, Process hostname/port, syncPlots and the remote-control",
            "# port. IQR's random draws (rand()) were unseeded; neurosim draws the same",
            "# distributions from `seed`.",
            "",
        ]
        return lines

    # -- processes and groups --------------------------------------------------------------

    def name_groups(self, proc: ET.Element) -> list[str]:
        names = []
        for g in _kids(proc, "Group"):
            iqr = g.get("name") or g.get("id") or "group"
            name = _unique(_safe_name(iqr, "group"), self.groups_taken)
            gid = g.get("id")
            if gid is not None:
                if gid in self.group_names:
                    self.note(g, None, f"group id '{gid}' is used twice; references go to the "
                              f"first group ('{self.group_names[gid]}')", f"group '{name}'")
                else:
                    self.group_names[gid] = name
            names.append(name)
        return names

    def process(self, proc: ET.Element, pname: str, gnames: list[str]) -> dict:
        path = ("processes", pname)
        out: dict[str, Any] = {}
        if _note_text(proc):
            out["doc"] = _note_text(proc)
        iqr = proc.get("name") or ""
        if iqr != pname:
            self.yaml.comment(path, f"IQR process {json.dumps(iqr)} (id {proc.get('id')})")
        module = _first(proc, "Module")
        if module is not None:
            self.module(module, proc, path + ("groups",), pname)
        groups = _kids(proc, "Group")
        if (proc.get("path") or "").strip() and not groups:
            self.note(proc, path + ("groups",), f"the process links the external file "
                      f"'{proc.get('path')}'; only groups inside the system file are "
                      "imported", f"process '{pname}'")
        out["groups"] = {}
        for g, gname in zip(groups, gnames, strict=True):
            out["groups"][gname] = self.group(g, path + ("groups", gname))
        return out

    def module(self, m: ET.Element, proc: ET.Element, path: tuple, pname: str) -> None:
        mtype = m.get("name") or "?"
        enabled = (proc.get("enableModule") or "true").strip().lower() != "false"
        params: dict[str, Any] = {}
        for p in _kids(m, "Parameter"):
            params[p.get("name") or "?"] = _natural(p.get("value") or "")
        sides = {"InputFromGroup": ("inputs", {}), "OutputToGroup": ("outputs", {})}
        for holder in _kids(m, "XRefHolder"):
            side = sides.get(holder.get("name") or "")
            if side is None:
                self.note(holder, None, f"module XRefHolder '{holder.get('name')}' is unknown; "
                          "ignored", f"process '{pname}'")
                continue
            for x in _kids(holder, "XRef"):
                gid = x.get("target") or ""
                side[1][x.get("name") or "?"] = self.group_names.get(gid, f"<no group {gid}>")
        module: dict[str, Any] = {"type": mtype, "params": params}
        for key, refs in sides.values():
            module[key] = refs
        state = "enabled" if enabled else "disabled"
        self.note(m, None, f"module '{mtype}' ({state} in IQR): neurosim has no such module "
                  "(hardware/video I/O); it is written as a comment and its groups are kept "
                  "without the module's input and output", f"process '{pname}'")
        body = ["module:"]
        _Yaml()._mapping(module, 2, ("module",), body)
        self.yaml.block(path, [
            f"# IQR module '{_comment_text(mtype)}' ({state}) has no neurosim equivalent and is",
            "# not imported: the groups below get no module input and feed no module. For",
            "# reference (inputs: module port <- group act; outputs: module port -> group):",
            *(f"# {ln}" for ln in body),
        ])

    def group(self, g: ET.Element, path: tuple) -> dict:
        gname = path[-1]
        what = f"group '{gname}'"
        out: dict[str, Any] = {}
        iqr = g.get("name")
        if iqr != gname:
            self.yaml.comment(path, f"IQR group {json.dumps(iqr or '')} (id {g.get('id')})")
        self.topology(g, path, out, what)
        out["neuron"] = self.neuron(g, path + ("neuron",), what)
        self.group_types[gname] = out["neuron"]["type"]
        self.group_shapes[gname] = out.get("shape") if "points" not in out.get(
            "topology", {}) else None
        if _note_text(g):
            out["doc"] = _note_text(g)
        self.n_groups += 1
        return out

    def topology(self, g: ET.Element, path: tuple, out: dict, what: str) -> None:
        topo = _first(_first(g, "Topology"), "TopologyRect", "TopologySparse", "TopologyHex")
        if topo is None:
            self.note(g, path + ("shape",), "no TopologyRect/TopologySparse; imported as a "
                      "single cell (IQR's default 1 x 1)", what)
            out["shape"] = [1, 1]
            return
        if topo.tag == "TopologySparse":
            self.sparse(topo, path, out, what)
            return
        if topo.tag == "TopologyHex":
            self.note(topo, path + ("shape",), "TopologyHex is disabled in IQR and unknown "
                      "here; imported as a rectangle of the same hcount x vcount", what)
        shape = []
        for attr in ("hcount", "vcount"):
            text = topo.get(attr, "1")
            n, exact = _positive_int(text)
            if not exact:
                self.note(topo, path + ("shape",), f"{attr}='{text}' is not a size >= 1; "
                          f"{n} is used", what)
            shape.append(n)
        out["shape"] = shape
        wrap_x = _true(topo.get("cylinderVert"))
        wrap_y = _true(topo.get("cylinderHor"))
        if topo.tag == "TopologyRect" and (wrap_x or wrap_y):
            t: dict[str, Any] = {"type": "rect"}
            if wrap_x:
                t["wrap_x"] = True
            if wrap_y:
                t["wrap_y"] = True
            out["topology"] = t

    def sparse(self, topo: ET.Element, path: tuple, out: dict, what: str) -> None:
        tpath = path + ("topology",)
        pts: list[list[int]] = []
        seen: set[tuple[int, int]] = set()
        for pt in _kids(topo, "Point"):
            xy = self.point(pt, tpath, what, "sparse site", iqr_drops=True)
            if xy is None:
                continue
            if tuple(xy) in seen:
                self.note(pt, tpath, f"sparse site ({xy[0]}, {xy[1]}) is listed twice; kept "
                          "once (IQR keeps a second cell that nothing can address)", what)
                continue
            seen.add(tuple(xy))
            pts.append(xy)
        if not pts:
            raise self.error(topo, f"{what}: TopologySparse has no site with x >= 1 and y >= 1")
        out["topology"] = {"type": "sparse", "points": pts}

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

    def neuron(self, g: ET.Element, path: tuple, what: str) -> dict:
        n = _first(g, "Neuron")
        if n is None:
            self.note(g, path, "no <Neuron>; IQR's default type for new groups, "
                      "linear_threshold, is used", what)
            return {"type": "linear_threshold"}
        iqr_type = n.get("name") or ""
        ns_type = NEURON_TYPES.get(iqr_type)
        raw = [(p.get("name") or "", p.get("value"), p) for p in _kids(n, "Parameter")]
        if ns_type is None:
            ns_type = "linear_threshold"
            hint = ""
            if {"spkAmpl", "vmReset"} & {k for k, _, _ in raw}:
                hint = " (its parameters suggest an Integrate & fire variant: consider " \
                       "type integrate_fire)"
            self.note(n, path, f"WARNING: IQR neuron type '{iqr_type}' is not a standard "
                      f"type (a user-defined type whose code is not in the file); the group "
                      f"is kept as linear_threshold{hint}. Review its dynamics.", what)
        model = NEURONS.get(ns_type).Params
        values = self.map_params(n, raw, NEURON_PARAMS, model, ns_type, path, what)
        params = self.params(model, values, path, what)
        params = self.check_neuron(ns_type, params, n, path, what)
        return {"type": ns_type, **params}

    def check_neuron(self, ns_type: str, params: dict, el: ET.Element, path: tuple,
                     what: str) -> dict:
        cls = NEURONS.get(ns_type)
        try:
            p = cls.Params.model_validate_json(json.dumps(params), strict=True)
        except ValidationError:  # pragma: no cover - every field was validated alone
            return {}
        if cls.check(p) and getattr(p, "clip", False) and p.vm_min > p.vm_max:
            # IQR's min(max(v, vmMin), vmMax) is then vmMax for every v: the same as lo = hi
            self.note(el, path, f"clipVm with vmMin ({p.vm_min}) > vmMax ({p.vm_max}): IQR "
                      f"clips every v to vmMax; vm_min is set to vm_max ({p.vm_max}), which "
                      "does the same", what)
            params = {**params, "vm_min": p.vm_max}
        return params

    # -- connections -----------------------------------------------------------------------

    def connection(self, c: ET.Element, index: int, taken: set[str]) -> dict | None:
        iqr = c.get("name") or ""
        name = _unique(_safe_name(iqr or "connection", "connection"), taken)
        path = ("connections", index)
        what = f"connection '{name}'"
        ends = {}
        for end in ("source", "target"):
            gid = c.get(end)
            if gid is None:
                raise self.error(c, f"connection {json.dumps(iqr)}: no '{end}' attribute")
            if gid not in self.group_names:
                raise self.error(c, f"connection {json.dumps(iqr)}: {end} '{gid}' is not the "
                                 "id of a group in this file")
            ends[end] = self.group_names[gid]
        self.yaml.comment(path, f"IQR connection {json.dumps(iqr)} (id {c.get('id')})")
        out: dict[str, Any] = {"name": name, **ends}
        kind = c.get("type")
        if kind in KINDS:
            out["kind"] = kind
        else:
            out["kind"] = "excitatory"
            if kind is not None:
                self.note(c, path + ("kind",), f"connection type '{kind}' is not excitatory, "
                          "inhibitory or modulatory; excitatory, as IQR treats it", what,
                          loss=False)
        pattern = self.pattern(c, path + ("pattern",), what, ends)
        if pattern is None:
            self.note(c, None, "no synapse can come out of its pattern; the connection is "
                      "left out (IQR refuses to start such a system)", what)
            for k in [k for k in self.yaml.comments if k[:2] == path]:
                del self.yaml.comments[k]
            taken.discard(name)
            return None
        out["pattern"] = pattern
        out["arborization"] = self.arborization(c, path + ("arborization",), what)
        out["delay"] = self.function(c, "DelayFunction", "delay", path + ("delay",), what)
        out["attenuation"] = self.function(c, "AttenuationFunction", "attenuation",
                                           path + ("attenuation",), what)
        synapse, feedback = self.synapse(c, path + ("synapse",), ends["target"], what)
        out["synapse"] = synapse
        if feedback:
            out["feedback"] = feedback
        if _note_text(c):
            out["doc"] = _note_text(c)
        return out

    def subpopulation(self, el: ET.Element | None, path: tuple, what: str, side: str,
                      lists: bool, group: str) -> Any:
        """``all``, ``{region: ...}`` or ``{points: ...}``; None when a list has no point."""
        if el is None:
            self.note(None, path, f"the pattern has no {side} sub-population; 'all' is used",
                      what)
            return "all"
        if el.tag == "All":
            return "all"
        if el.tag == "Region":
            box = []
            for attr in ("xstart", "ystart", "width", "height"):
                text = el.get(attr, "1")
                v, exact = _positive_int(text)
                if not exact:
                    self.note(el, path, f"{side} Region {attr}='{text}' is not an integer "
                              f">= 1; {v} is used", what)
                box.append(v)
            return {"region": self.fit_region(box, group, el, path, what, side)}
        if el.tag == "List" and lists:
            pts = [xy for pt in _kids(el, "Point")
                   if (xy := self.point(pt, path, what, f"{side} list point")) is not None]
            return {"points": pts} if pts else None
        self.note(el, path, f"<{el.tag}> is not a {side} sub-population of this pattern; "
                  "'all' is used", what)
        return "all"

    def fit_region(self, box: list[int], group: str, el: ET.Element, path: tuple, what: str,
                   side: str) -> list[int]:
        """Apply IQR's shift/shrink to a region that starts outside its rectangular group.

        IQR (iqr.md §4.1): if xstart - 1 + width > W then xstart = W - width + 1, and if that is
        < 1 then xstart = 1 and width = W; y likewise. neurosim does the same for overhanging
        regions but refuses one that starts outside the group, so that case is fixed here.
        """
        shape = self.group_shapes.get(group)
        if shape is None or (box[0] <= shape[0] and box[1] <= shape[1]):
            return box
        out = list(box)
        for axis, size in enumerate(shape):
            start, extent = out[axis], out[axis + 2]
            if start - 1 + extent > size:
                start = size - extent + 1
                if start < 1:
                    start, extent = 1, size
            out[axis], out[axis + 2] = start, extent
        self.note(el, path, f"{side} Region {box} starts outside '{group}' ({shape[0]} x "
                  f"{shape[1]}); shifted to {out} as IQR does at start", what, loss=False)
        return out

    def pattern(self, c: ET.Element, path: tuple, what: str, ends: dict) -> dict | None:
        kid = _first(_first(c, "Pattern"))
        if kid is None:
            self.note(c, path, "no <Pattern>; foreach all x all is used", what)
            return {"type": "foreach", "source": "all", "target": "all"}
        if kid.tag in ("PatternMapped", "PatternForeach"):
            mapped = kid.tag == "PatternMapped"
            subs = _kids(kid) + [None, None]
            src = self.subpopulation(subs[0], path, what, "source", not mapped, ends["source"])
            tgt = self.subpopulation(subs[1], path, what, "target", not mapped, ends["target"])
            if src is None or tgt is None:
                return None
            if not mapped:
                return {"type": "foreach", "source": src, "target": tgt}
            mode = kid.get("type", "center")
            if mode not in ("center", "all"):
                self.note(kid, path, f"PatternMapped type '{mode}' is not center or all; "
                          "center is used", what)
                mode = "center"
            return {"type": "mapped", "mode": mode, "source": src, "target": tgt}
        if kid.tag == "PatternTuples":
            tuples = []
            for tup in _kids(kid, "Tuple"):
                sides = []
                for tag, side in (("SourceList", "source"), ("TargetList", "target")):
                    pts = [xy for pt in _kids(_first(tup, tag), "Point")
                           if (xy := self.point(pt, path, what, f"tuple {side} point"))
                           is not None]
                    sides.append(pts)
                if sides[0] and sides[1]:
                    tuples.append({"source": sides[0], "target": sides[1]})
                else:
                    self.note(tup, path, "a tuple with an empty side is removed, as IQR does",
                              what, loss=False)
            return {"type": "tuples", "tuples": tuples} if tuples else None
        self.note(kid, path, f"unknown pattern <{kid.tag}>; foreach all x all is used", what)
        return {"type": "foreach", "source": "all", "target": "all"}

    def arborization(self, c: ET.Element, path: tuple, what: str) -> dict:
        kid = _first(_first(c, "Arborization"))
        if kid is None:
            self.note(c, path, "no <Arborization>; rect 1 x 1 is used", what)
            return {"type": "rect"}
        known = ARBORIZATION_TYPES.get(kid.tag)
        if known is None:
            self.note(kid, path, f"unknown arborization <{kid.tag}>; rect 1 x 1 is used", what)
            return {"type": "rect"}
        ns_type, attrs = known
        model = ARBORIZATIONS.get(ns_type).Params
        raw = [(ns, iqr, kid.get(iqr), kid) for iqr, ns in {**attrs, **_ARB_COMMON}.items()
               if kid.get(iqr) is not None]
        return {"type": ns_type, **self.params(model, raw, path, what, f"{kid.tag}@")}

    def function(self, c: ET.Element, tag: str, role: str, path: tuple, what: str) -> dict:
        zero: Any = 0 if role == "delay" else 0.0
        holder = _first(c, tag)
        kid = _first(holder)
        if holder is None:
            self.note(c, path, f"no <{tag}> (older IQR files omit it); IQR's default "
                      "FunUniform 0 is used" + (" (gain 1)" if role == "attenuation" else ""),
                      what, loss=False)
            return {"type": "uniform", "value": zero}
        known = FUNCTION_TYPES.get(kid.tag) if kid is not None else None
        if known is None:
            desc = f"<{kid.tag}>" if kid is not None else "nothing"
            why = " is not implemented in IQR" if kid is not None and kid.tag == "FunKernel" \
                else " is not an IQR function"
            self.note(holder, path, f"{tag} holds {desc}, which{why}; uniform 0 is used", what)
            return {"type": "uniform", "value": zero}
        ns_type, attrs = known
        fn = FUNCTIONS.get(ns_type)
        model = fn.DelayParams if role == "delay" else fn.AttenuationParams
        if kid.tag == "FunRandom" and kid.get("max") is None and kid.get("probability"):
            self.note(kid, path, f"FunRandom probability={kid.get('probability')} (the DTD's "
                      "name) is not read by IQR, which reads max; max = 0 as in IQR", what,
                      loss=False)
        raw = [(ns, iqr, kid.get(iqr), kid) for iqr, ns in attrs.items()
               if kid.get(iqr) is not None]
        return {"type": ns_type, **self.params(model, raw, path, what, f"{tag} {kid.tag}@")}

    def synapse(self, c: ET.Element, path: tuple, target: str,
                what: str) -> tuple[dict, dict]:
        s = _first(c, "Synapse")
        if s is None:
            self.note(c, path, "no <Synapse>; IQR's default synapseFixedWeight (weight 1) is "
                      "used", what, loss=False)
            return {"type": "fixed", "weight": 1.0}, {}
        iqr_type = s.get("name") or ""
        ns_type = SYNAPSE_TYPES.get(iqr_type)
        if iqr_type == "synapseTest":
            ns_type = "fixed"
            self.note(s, path, "synapseTest (IQR's developer test synapse, psp = weight * x) "
                      "is imported as fixed", what, loss=False)
        elif ns_type is None:
            ns_type = "fixed"
            self.note(s, path, f"WARNING: IQR synapse type '{iqr_type}' is not a standard type "
                      "(user-defined, its code is not in the file); imported as fixed. Review "
                      "its dynamics.", what)
        tgt_type = self.group_types.get(target, "linear_threshold")
        tgt_states = NEURONS.get(tgt_type).feedback
        if ns_type == "apical_shunt" and "shunt" not in tgt_states:
            self.note(s, path, f"synapseApicalShunt needs a Pyramidal target (its shunt "
                      f"state), but '{target}' is {tgt_type} (IQR fails at start); imported "
                      "as fixed weight 1", what)
            ns_type = "fixed"
        cls = SYNAPSES.get(ns_type)
        given = []
        for p in _kids(s, "Parameter"):
            iqr_name, text = p.get("name") or "", p.get("value")
            if ns_type == "hebbian" and iqr_name == "decay":
                self.note(p, path, f"IQR's Hebbian decay={text} is declared but ignored by "
                          "IQR's code, so it is not mapped (neurosim's decay stays 0 and the "
                          "dynamics stay IQR's)", what, loss=False)
            else:
                given.append((iqr_name, text, p))
        raw = self.map_params(s, given, SYNAPSE_PARAMS, cls.Params, ns_type, path, what)
        synapse = {"type": ns_type, **self.params(cls.Params, raw, path, what)}
        feedback = self.feedback(s, cls, tgt_type, tgt_states, path, target, what)
        return synapse, feedback

    def feedback(self, s: ET.Element, cls: Any, tgt_type: str, tgt_states: tuple,
                 path: tuple, target: str, what: str) -> dict:
        out: dict[str, str] = {}
        holders = [h for h in _kids(s, "XRefHolder")
                   if (h.get("name") or "") in ("Freedback", "Feedback")]
        for h in _kids(s, "XRefHolder"):
            if h not in holders:
                self.note(h, path, f"synapse XRefHolder '{h.get('name')}' is unknown; ignored",
                          what)
        for x in (x for h in holders for x in _kids(h, "XRef")):
            iqr_in, iqr_state = x.get("name") or "", x.get("target") or ""
            ns_in = FEEDBACK_INPUTS.get(iqr_in, iqr_in)
            if ns_in is None or ns_in not in cls.feedback:
                if ns_in is not None:
                    self.note(x, path, f"feedback input '{iqr_in}' -> '{iqr_state}' has no "
                              f"counterpart in {cls.type_name}; dropped", what, loss=False)
                continue
            state = STATE_NAMES.get(iqr_state, iqr_state)
            if state not in tgt_states:
                self.note(x, path, f"feedback '{iqr_in}' reads state '{iqr_state}', which "
                          f"'{target}' ({tgt_type}) does not offer; the default "
                          f"'{cls.feedback[ns_in]}' is used", what)
                continue
            out[ns_in] = state
        for ns_in, default in cls.feedback.items():
            if ns_in not in out and default in tgt_states:
                self.note(s, path, f"feedback input '{ns_in}' is not bound in the file (IQR "
                          f"fails at start); bound to the target's '{default}'", what)
                out[ns_in] = default
        return out


def _positive_int(text: str) -> tuple[int, bool]:
    """Read an IQR integer attribute as ``(value >= 1, whether the text was exactly it)``."""
    try:
        n = int(round(float(text)))
    except ValueError:
        n = 0
    return max(n, 1), n >= 1 and str(n) == text.strip()


def _true(text: str | None) -> bool:
    return (text or "").strip().lower() in ("true", "1")


def _natural(text: str) -> Any:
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


# --------------------------------------------------------------------------------------------
# public API and CLI
# --------------------------------------------------------------------------------------------


def _run(path: str | Path) -> tuple[str, _Importer]:
    imp = _Importer(Path(path), str(path))
    return imp.convert(), imp


def convert(path: str | Path) -> str:
    """Convert an IQR system file into neurosim YAML text.

    Parameters
    ----------
    path : str or pathlib.Path
        The ``.iqr`` file (IQR 1.x/2.x system XML, ``iqrSystem.dtd``).

    Returns
    -------
    str
        The system as neurosim YAML, starting with a comment block that names the source file
        and lists what could not be carried over. It validates with :func:`neurosim.loads`.

    Raises
    ------
    neurosim.errors.ConfigError
        If the file is missing or unreadable, is not XML (with ``FILE:LINE:COL`` from the XML
        parser), is not an IQR system (root element other than ``<System>``), or a connection
        refers to a group id that is not in the file.
    """
    return _run(path)[0]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``import-iqr`` subcommand to ``neurosim``'s subparsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``ArgumentParser.add_subparsers`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The ``import-iqr`` parser (its ``func`` default is :func:`cmd_import`).
    """
    p = subparsers.add_parser(
        "import-iqr", help="convert an IQR system file (.iqr) to neurosim YAML",
        description="Convert an IQR system file (.iqr) to a neurosim system (YAML). What "
                    "cannot be carried over (e.g. hardware modules) is listed in the header "
                    "comment and commented next to the item.")
    p.add_argument("file", metavar="FILE.iqr", help="IQR system file")
    p.add_argument("-o", "--output", metavar="FILE.yaml",
                   help="write the YAML here (default: standard output)")
    p.set_defaults(func=cmd_import)
    return p


def cmd_import(args: argparse.Namespace) -> int:
    """Run ``neurosim import-iqr``: convert ``args.file``, write it to ``args.output`` or stdout.

    The result is then validated and built; if that fails (e.g. an ``ArbRandom`` count larger
    than its group, which makes IQR hang), the file is still written and a warning says why.

    Parameters
    ----------
    args : argparse.Namespace
        ``file`` and ``output`` (None: standard output).

    Returns
    -------
    int
        0 on success.

    Raises
    ------
    neurosim.errors.ConfigError
        For a bad input file (see :func:`convert`) or an output that cannot be written.
    """
    out = getattr(args, "output", None)
    if out is not None and Path(out).exists() and Path(out).resolve() == \
            Path(args.file).resolve():
        raise ConfigError(f"refusing to overwrite the input file {args.file}", Location(out))
    text, imp = _run(args.file)
    if out is None:
        sys.stdout.write(text)
        sys.stdout.flush()
    else:
        try:
            Path(out).write_text(text, encoding="utf-8")
        except OSError as exc:
            raise ConfigError(f"cannot write {out}: {exc.strerror}", Location(out)) from None
        print(f"{args.file} -> {out}: {imp.n_groups} group(s), {imp.n_connections} "
              f"connection(s), {len(imp.losses)} item(s) not carried over or changed "
              "(see the header)", file=sys.stderr)
    _check(text, out or f"{args.file} (converted)")
    return 0


def _check(text: str, name: str) -> None:
    """Warn on stderr when the converted system does not validate or build."""
    from .build import build
    from .spec import loads

    try:
        build(loads(text, name))
    except ConfigError as exc:
        print(f"warning: the imported system does not build as it is:\n{exc}", file=sys.stderr)
