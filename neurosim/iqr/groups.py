"""Processes and groups: topologies, neuron types and parameters, IQR modules as comments."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from typing import Any

from pydantic import ValidationError

from ..spec.commented import CommentedYaml, comment_text
from ..spec.load import validate_strict
from ..types.registry import NEURONS
from .conversion import Conversion
from .reader import first, is_true, kids, natural, note_text, positive_int, safe_name, unique
from .tables import NEURON_PARAMS, NEURON_TYPES

__all__ = ["GroupReader"]


class GroupReader(Conversion):
    """Reads the ``<Process>`` elements: their groups and (as comments) their modules."""

    def name_groups(self, proc: ET.Element) -> list[str]:
        """Name the process's groups (unique, YAML-safe) and map their ids to the names."""
        names = []
        for g in kids(proc, "Group"):
            iqr = g.get("name") or g.get("id") or "group"
            name = unique(safe_name(iqr, "group"), self.groups_taken)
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
        """Return the YAML mapping of one ``<Process>`` (its groups; a module as a comment)."""
        path = ("processes", pname)
        out: dict[str, Any] = {}
        if note_text(proc):
            out["doc"] = note_text(proc)
        iqr = proc.get("name") or ""
        if iqr != pname:
            self.yaml.comment(path, f"IQR process {json.dumps(iqr)} (id {proc.get('id')})")
        module = first(proc, "Module")
        if module is not None:
            self.module(module, proc, path + ("groups",), pname)
        groups = kids(proc, "Group")
        if (proc.get("path") or "").strip() and not groups:
            self.note(proc, path + ("groups",), f"the process links the external file "
                      f"'{proc.get('path')}'; only groups inside the system file are "
                      "imported", f"process '{pname}'")
        out["groups"] = {}
        for g, gname in zip(groups, gnames, strict=True):
            out["groups"][gname] = self.group(g, path + ("groups", gname))
        return out

    def module(self, m: ET.Element, proc: ET.Element, path: tuple, pname: str) -> None:
        """Write an IQR module as a commented-out block before the process's groups."""
        mtype = m.get("name") or "?"
        enabled = (proc.get("enableModule") or "true").strip().lower() != "false"
        params: dict[str, Any] = {}
        for p in kids(m, "Parameter"):
            params[p.get("name") or "?"] = natural(p.get("value") or "")
        sides: dict[str, tuple[str, dict[str, str]]] = {
            "InputFromGroup": ("inputs", {}), "OutputToGroup": ("outputs", {})}
        for holder in kids(m, "XRefHolder"):
            side = sides.get(holder.get("name") or "")
            if side is None:
                self.note(holder, None, f"module XRefHolder '{holder.get('name')}' is unknown; "
                          "ignored", f"process '{pname}'")
                continue
            for x in kids(holder, "XRef"):
                gid = x.get("target") or ""
                side[1][x.get("name") or "?"] = self.group_names.get(gid, f"<no group {gid}>")
        module: dict[str, Any] = {"type": mtype, "params": params}
        for key, refs in sides.values():
            module[key] = refs
        state = "enabled" if enabled else "disabled"
        self.note(m, None, f"module '{mtype}' ({state} in IQR): neurosim has no such module "
                  "(hardware/video I/O); it is written as a comment and its groups are kept "
                  "without the module's input and output", f"process '{pname}'")
        body = ["module:", *CommentedYaml().render(module, 2, ("module",))]
        self.yaml.block(path, [
            f"# IQR module '{comment_text(mtype)}' ({state}) has no neurosim equivalent and is",
            "# not imported: the groups below get no module input and feed no module. For",
            "# reference (inputs: module port <- group act; outputs: module port -> group):",
            *(f"# {ln}" for ln in body),
        ])

    def group(self, g: ET.Element, path: tuple) -> dict:
        """Return the YAML mapping of one ``<Group>`` at ``path``."""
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
        if note_text(g):
            out["doc"] = note_text(g)
        self.n_groups += 1
        return out

    def topology(self, g: ET.Element, path: tuple, out: dict, what: str) -> None:
        """Set ``shape`` (and ``topology``) of ``out`` from the group's topology."""
        topo = first(first(g, "Topology"), "TopologyRect", "TopologySparse", "TopologyHex")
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
            n, exact = positive_int(text)
            if not exact:
                self.note(topo, path + ("shape",), f"{attr}='{text}' is not a size >= 1; "
                          f"{n} is used", what)
            shape.append(n)
        out["shape"] = shape
        wrap_x = is_true(topo.get("cylinderVert"))
        wrap_y = is_true(topo.get("cylinderHor"))
        if topo.tag == "TopologyRect" and (wrap_x or wrap_y):
            t: dict[str, Any] = {"type": "rect"}
            if wrap_x:
                t["wrap_x"] = True
            if wrap_y:
                t["wrap_y"] = True
            out["topology"] = t

    def sparse(self, topo: ET.Element, path: tuple, out: dict, what: str) -> None:
        """Set ``out``'s sparse topology from a ``TopologySparse``."""
        tpath = path + ("topology",)
        pts: list[list[int]] = []
        seen: set[tuple[int, ...]] = set()
        for pt in kids(topo, "Point"):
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

    def neuron(self, g: ET.Element, path: tuple, what: str) -> dict:
        """Return the ``neuron`` mapping of a group (type and parameters)."""
        n = first(g, "Neuron")
        if n is None:
            self.note(g, path, "no <Neuron>; IQR's default type for new groups, "
                      "linear_threshold, is used", what)
            return {"type": "linear_threshold"}
        iqr_type = n.get("name") or ""
        ns_type = NEURON_TYPES.get(iqr_type)
        raw = [(p.get("name") or "", p.get("value"), p) for p in kids(n, "Parameter")]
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
        """Fix what IQR accepts across parameters but neurosim rejects (clip bounds)."""
        cls = NEURONS.get(ns_type)
        try:
            p = validate_strict(cls.Params, params)
        except ValidationError:  # pragma: no cover - every field was validated alone
            return {}
        if cls.check(p) and getattr(p, "clip", False) and p.vm_min > p.vm_max:
            # IQR's min(max(v, vmMin), vmMax) is then vmMax for every v: the same as lo = hi
            self.note(el, path, f"clipVm with vmMin ({p.vm_min}) > vmMax ({p.vm_max}): IQR "
                      f"clips every v to vmMax; vm_min is set to vm_max ({p.vm_max}), which "
                      "does the same", what)
            params = {**params, "vm_min": p.vm_max}
        return params
