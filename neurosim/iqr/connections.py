"""Connections: patterns, arborizations, delay and attenuation functions, synapses, feedback."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from typing import Any

from ..types.registry import ARBORIZATIONS, FUNCTIONS, NEURONS, SYNAPSES
from .conversion import Conversion
from .reader import first, kids, note_text, positive_int, safe_name, unique
from .tables import (
    ARB_COMMON,
    ARBORIZATION_TYPES,
    FEEDBACK_INPUTS,
    FUNCTION_TYPES,
    KINDS,
    STATE_NAMES,
    SYNAPSE_PARAMS,
    SYNAPSE_TYPES,
)

__all__ = ["ConnectionReader"]


class ConnectionReader(Conversion):
    """Reads the ``<Connection>`` elements (after the groups, whose names and types it uses)."""

    def connection(self, c: ET.Element, index: int, taken: set[str]) -> dict | None:
        """Return the YAML mapping of one ``<Connection>`` (None: left out, with a note)."""
        iqr = c.get("name") or ""
        name = unique(safe_name(iqr or "connection", "connection"), taken)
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
        if note_text(c):
            out["doc"] = note_text(c)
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
                v, exact = positive_int(text)
                if not exact:
                    self.note(el, path, f"{side} Region {attr}='{text}' is not an integer "
                              f">= 1; {v} is used", what)
                box.append(v)
            return {"region": self.fit_region(box, group, el, path, what, side)}
        if el.tag == "List" and lists:
            pts = [xy for pt in kids(el, "Point")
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
        """Return the ``pattern`` mapping (None when no synapse can come out of it)."""
        kid = first(first(c, "Pattern"))
        if kid is None:
            self.note(c, path, "no <Pattern>; foreach all x all is used", what)
            return {"type": "foreach", "source": "all", "target": "all"}
        if kid.tag in ("PatternMapped", "PatternForeach"):
            mapped = kid.tag == "PatternMapped"
            subs = kids(kid) + [None, None]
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
            for tup in kids(kid, "Tuple"):
                sides = []
                for tag, side in (("SourceList", "source"), ("TargetList", "target")):
                    pts = [xy for pt in kids(first(tup, tag), "Point")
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
        """Return the ``arborization`` mapping (``rect`` 1 x 1 when missing or unknown)."""
        kid = first(first(c, "Arborization"))
        if kid is None:
            self.note(c, path, "no <Arborization>; rect 1 x 1 is used", what)
            return {"type": "rect"}
        known = ARBORIZATION_TYPES.get(kid.tag)
        if known is None:
            self.note(kid, path, f"unknown arborization <{kid.tag}>; rect 1 x 1 is used", what)
            return {"type": "rect"}
        ns_type, attrs = known
        model = ARBORIZATIONS.get(ns_type).Params
        raw = [(ns, iqr, text, kid) for iqr, ns in {**attrs, **ARB_COMMON}.items()
               if (text := kid.get(iqr)) is not None]
        return {"type": ns_type, **self.params(model, raw, path, what, f"{kid.tag}@")}

    def function(self, c: ET.Element, tag: str, role: str, path: tuple, what: str) -> dict:
        """Return a delay or attenuation function (``role``) from the ``tag`` holder."""
        zero: Any = 0 if role == "delay" else 0.0
        holder = first(c, tag)
        kid = first(holder)
        if holder is None:
            self.note(c, path, f"no <{tag}> (older IQR files omit it); IQR's default "
                      "FunUniform 0 is used" + (" (gain 1)" if role == "attenuation" else ""),
                      what, loss=False)
            return {"type": "uniform", "value": zero}
        known = FUNCTION_TYPES.get(kid.tag) if kid is not None else None
        if kid is None or known is None:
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
        raw = [(ns, iqr, text, kid) for iqr, ns in attrs.items()
               if (text := kid.get(iqr)) is not None]
        return {"type": ns_type, **self.params(model, raw, path, what, f"{tag} {kid.tag}@")}

    def synapse(self, c: ET.Element, path: tuple, target: str,
                what: str) -> tuple[dict, dict]:
        """Return ``(synapse, feedback)`` of a connection onto the group ``target``."""
        s = first(c, "Synapse")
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
        for p in kids(s, "Parameter"):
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
        """Return the synapse's feedback bindings (input -> post-synaptic state)."""
        out: dict[str, str] = {}
        holders = [h for h in kids(s, "XRefHolder")
                   if (h.get("name") or "") in ("Freedback", "Feedback")]
        for h in kids(s, "XRefHolder"):
            if h not in holders:
                self.note(h, path, f"synapse XRefHolder '{h.get('name')}' is unknown; ignored",
                          what)
        for x in (x for h in holders for x in kids(h, "XRef")):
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
