"""Mutated IQR system files for tests/test_fuzz.py: the real ``.iqr`` files, broken.

A case takes one of tests/iqr/*.iqr or ../shared/iqr-examples/*.iqr (when present) and mutates
its element tree (attributes given other or extreme values, deleted or added; elements deleted,
doubled, repeated, moved, renamed or given text), its text (truncated, a byte flipped or
inserted) or both, and may add an XML entity trick: a billion laughs, a quadratic blowup, an
external entity or DTD naming a local file (XXE: its secret must never reach the output), a
recursive or undefined entity, an entity holding markup, bad character references.
"""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from functools import cache
from pathlib import Path
from typing import Any

from hypothesis import strategies as st

from .fuzz_spec import ROOT, edit_bytes

#: the fixtures, and the real IQR files of the references when they are there
SOURCES = [ROOT / "tests" / "iqr", ROOT.parent / "shared" / "iqr-examples"]
#: what the XXE cases' local file holds; no output may contain it
SECRET = "SECRET-7f3a-NOT-FOR-OUTPUT"

VALUES = ["", " ", "nan", "NaN", "inf", "-inf", "Infinity", "1e308", "-1e308", "1e400",
          "-1", "0", "-0", "0.0", "1", "2", "9223372036854775808", "-9223372036854775809",
          "18446744073709551616", "1e-400", "5e-324", "0x10", " 3 ", "3.5", "1,5", "abc",
          "true", "false", "TRUE", "1e6", "100000", "9" * 400, "\u202eevil", "🐜", "名前",
          "a\"b", "a'b", "a: b", "- x", "#x", "{}", "[", "&amp;", "\\", "x" * 5000, "->", "a->b",
          "null", "~", "include", "type", "\t", "\n", "a\nb", "\u2028", "\x85"]
TAGS = ["All", "ArbAll", "ArbEllipse", "ArbEllipseWindow", "ArbRandom", "ArbRect",
        "ArbRectWindow", "Arborization", "AttenuationFunction", "Connection", "DelayFunction",
        "FunBlock", "FunGaussian", "FunKernel", "FunLinear", "FunRandom", "FunUniform", "Group",
        "List", "Module", "Neuron", "Note", "Parameter", "Pattern", "PatternForeach",
        "PatternMapped", "PatternTuples", "Point", "PointV", "Process", "Region", "SourceList",
        "Synapse", "System", "TargetList", "Topology", "TopologyHex", "TopologyRect",
        "TopologySparse", "Tuple", "XRef", "XRefHolder", "Junk", "x-y"]
ATTRS = ["APSource", "APTarget", "count", "cylesPerSecond", "cylinderHor", "cylinderVert",
         "direction", "enableModule", "hcount", "height", "id", "max", "min", "name", "offset",
         "orientation", "path", "probability", "sigma", "source", "target", "type", "value",
         "vcount", "width", "x", "xstart", "y", "ystart"]
INSERTS = [b"<", b">", b"&", b"&#0;", b'"', b"'", b"]]>", b"<!--", b"-->", b"<?xml?>",
           b"\x00", b"\xff", b"\xc3", b"\xed\xa0\x80", b"<![CDATA[", b"</System>", b"<System>",
           b"&lt;", b"&#xD800;", b"\r", b"\t", b"=", b" x=\"1\""]


@cache
def sources() -> dict[str, bytes]:
    """Every real IQR file -> its bytes, read once (a case must replay the same bytes)."""
    return {f.name: f.read_bytes() for d in SOURCES if d.is_dir() for f in sorted(d.glob("*.iqr"))}


def mutate_tree(draw: Any, root: ET.Element) -> None:
    """Apply one mutation to the element tree in place."""
    els = list(root.iter())
    parent = {k: p for p in els for k in p}
    el = draw(st.sampled_from(els))
    op = draw(st.sampled_from(["value", "value", "delete_attr", "add_attr", "delete", "double",
                               "repeat", "move", "rename", "text"]))
    value = st.one_of(st.sampled_from(VALUES), st.text(max_size=10).filter(_xml_text))
    if op == "value" and el.attrib:
        el.set(draw(st.sampled_from(sorted(el.attrib))), draw(value))
    elif op == "delete_attr" and el.attrib:
        del el.attrib[draw(st.sampled_from(sorted(el.attrib)))]
    elif op == "add_attr":
        el.set(draw(st.sampled_from(ATTRS)), draw(value))
    elif op in ("delete", "double", "repeat", "move") and el in parent:
        up = parent[el]
        if op == "delete":
            up.remove(el)
        elif op == "move":
            up.remove(el)
            draw(st.sampled_from([e for e in els if e is not el and e not in el.iter()])).append(el)
        else:
            for _ in range(1 if op == "double" else draw(st.sampled_from([10, 100, 500]))):
                up.append(copy.deepcopy(el))
    elif op == "rename":
        el.tag = draw(st.sampled_from(TAGS))
    elif op == "text":
        el.text = draw(value)


def _xml_text(s: str) -> bool:
    """Whether ``s`` can be written in XML at all (ElementTree would write it regardless)."""
    return all(c in "\t\n\r" or "\x20" <= c <= "\ud7ff" or "\ue000" <= c <= "\ufffd"
               or c >= "\U00010000" for c in s)


def mutate_text(draw: Any, raw: bytes) -> bytes:
    """Apply one text mutation to the bytes of a file."""
    return edit_bytes(draw, raw, draw(st.sampled_from(["truncate", "flip", "insert"])), INSERTS)


def entity_trick(draw: Any, body: str, where: Path) -> str:
    """Put one entity trick into a document given without its prolog (``<System ...>...``)."""
    secret = where / "secret.txt"
    secret.write_text(SECRET)
    dtd = where / "evil.dtd"
    dtd.write_text(f'<!ENTITY leak SYSTEM "file://{secret}">\n<!ENTITY inner "{SECRET}">\n')
    kind = draw(st.sampled_from(["laughs", "quadratic", "xxe", "xxe_attr", "param", "dtd",
                                 "recursive", "undefined", "markup", "charref"]))
    subset, ref = "", ""
    if kind == "laughs":
        subset = '<!ENTITY lol0 "lol">' + "".join(
            f'<!ENTITY lol{i} "{f"&lol{i - 1};" * 10}">' for i in range(1, 10))
        ref = "&lol9;"
    elif kind == "quadratic":
        subset, ref = f'<!ENTITY big "{"x" * 50_000}">', "&big;" * 5_000
    elif kind in ("xxe", "xxe_attr"):
        subset, ref = f'<!ENTITY leak SYSTEM "file://{secret}">', "&leak;"
    elif kind == "param":
        subset, ref = f'<!ENTITY % ext SYSTEM "file://{dtd}"> %ext;', "&leak;&inner;"
    elif kind == "recursive":
        subset, ref = '<!ENTITY a "&b;"><!ENTITY b "&a;">', "&a;"
    elif kind == "undefined":
        ref = "&nope;"
    elif kind == "markup":
        subset = ("<!ENTITY g '<Group id=\"zz\" name=\"zz\"><Topology><TopologyRect "
                  "hcount=\"1e308\" vcount=\"2\"/></Topology></Group>'>")
        ref = "&g;"
    elif kind == "charref":
        ref = draw(st.sampled_from(["&#0;", "&#xD800;", "&#x202e;", "&#1114111;", "&#1114112;",
                                    "&#x1F41C;", "&#;", "&#x;", "&#12a;"]))
    doctype = (f'<!DOCTYPE System SYSTEM "file://{dtd}">' if kind == "dtd" else
               f"<!DOCTYPE System [{subset}]>" if subset else "")
    if kind in ("xxe_attr", "laughs", "charref") and draw(st.booleans()):
        body = body.replace(' name="', f' name="{ref}', 1)  # in an attribute value
    else:  # as the text of the first Note, or of the system
        body = (body.replace("<Note>", f"<Note>{ref}", 1) if "<Note>" in body else
                body.replace(">", f">{ref}", 1))
    return f'<?xml version="1.0" encoding="UTF-8"?>\n{doctype}\n{body}'


def iqr_case(draw: Any, where: Path) -> Path:
    """Write one mutated IQR file in ``where`` and return its path."""
    name = draw(st.sampled_from(sorted(sources())))
    raw = sources()[name]
    how = draw(st.sampled_from(["tree", "text", "entity", "tree+entity", "tree+text"]))
    if how != "text":
        root = ET.fromstring(raw)
        if how != "entity":
            for _ in range(draw(st.integers(1, 3))):
                mutate_tree(draw, root)
        body = ET.tostring(root, encoding="unicode")
        text = (entity_trick(draw, body, where) if "entity" in how else
                f'<?xml version="1.0" encoding="UTF-8"?>\n{body}')
        raw = text.encode("utf-8")
    if "text" in how:
        for _ in range(draw(st.integers(1, 3))):
            raw = mutate_text(draw, raw)
    path = where / name
    path.write_bytes(raw)
    return path
