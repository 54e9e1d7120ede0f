"""The importer: one IQR system file to neurosim YAML, and the ``import-iqr`` command."""

from __future__ import annotations

import argparse
import json
import math
import sys
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

from ..errors import ConfigError, Location
from ..spec.commented import WIDTH, comment_text
from .connections import ConnectionReader
from .groups import GroupReader
from .reader import kids, note_text, parse_xml, safe_name, unique

__all__ = ["Importer", "add_parser", "cmd_import", "convert"]


class Importer(GroupReader, ConnectionReader):
    """One conversion of a whole system file: :meth:`convert` returns the YAML text."""

    def convert(self) -> str:
        """Convert the file; return the YAML text (header comment first)."""
        root, self.where = parse_xml(self.path, self.shown)
        if root.tag != "System":
            hint = (" (an IQR AER connectivity export, not a system)"
                    if root.tag == "AERExportSystem" else "")
            raise self.error(root, f"not an IQR system file: the root element is <{root.tag}>, "
                             f"expected <System>{hint}")
        data: dict[str, Any] = {"neurosim": 1, "name": root.get("name") or self.path.stem}
        if note_text(root):
            data["doc"] = note_text(root)
        self.cycles(root, data)
        processes = kids(root, "Process")
        for el in kids(root):
            if el.tag not in ("Process", "Connection", "Note"):
                self.note(el, None, f"element <{el.tag}> is not part of an IQR system file; "
                          "ignored")
        # name every group first: connections and module XRefs refer to groups by id
        names = [self.name_groups(p) for p in processes]
        data["processes"] = {}
        taken: set[str] = set()
        for p, gnames in zip(processes, names, strict=True):
            pname = unique(safe_name(p.get("name") or "process", "process"), taken)
            data["processes"][pname] = self.process(p, pname, gnames)
        data["connections"] = []
        ctaken: set[str] = set()
        for c in kids(root, "Connection"):
            conn = self.connection(c, len(data["connections"]), ctaken)
            if conn is not None:
                data["connections"].append(conn)
        self.n_connections = len(data["connections"])
        return "\n".join(self.header(root) + self.yaml.render(data)) + "\n"

    def cycles(self, root: ET.Element, data: dict) -> None:
        """Set ``dt`` from IQR's cycles per second, with a comment on pacing."""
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
        """Return the header comment lines: the source, what was not carried over."""
        info = ", ".join(f"{k} {comment_text(root.get(k) or '')}" for k in ("author", "date", "id")
                         if (root.get(k) or "").strip())
        lines = [f"# Imported by `neurosim import-iqr` from the IQR system file {self.shown}",
                 f"# IQR system {json.dumps(comment_text(root.get('name') or ''))}"
                 + (f" ({info})" if info else "") + ".", "#"]
        if self.losses:
            lines.append("# Not carried over or changed (details in the comments below):")
            for msg, places in self.losses.items():
                places = [p for p in places if p]
                if places:
                    msg = f"{', '.join(places)}: {msg}"
                wrapped = textwrap.wrap(comment_text(msg), WIDTH - 6) or [""]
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


def _run(path: str | Path) -> tuple[str, Importer]:
    imp = Importer(Path(path), str(path))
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
        The ``import-iqr`` parser; ``neurosim`` runs :func:`cmd_import` for it.
    """
    p = subparsers.add_parser(
        "import-iqr", help="convert an IQR system file (.iqr) to neurosim YAML",
        description="Convert an IQR system file (.iqr) to a neurosim system (YAML). What "
                    "cannot be carried over (e.g. hardware modules) is listed in the header "
                    "comment and commented next to the item.")
    p.add_argument("file", metavar="FILE.iqr", help="IQR system file")
    p.add_argument("-o", "--output", metavar="FILE.yaml",
                   help="write the YAML here (default: standard output)")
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
    from ..build import build
    from ..spec import loads

    try:
        build(loads(text, name))
    except ConfigError as exc:
        print(f"warning: the imported system does not build as it is:\n{exc}", file=sys.stderr)
