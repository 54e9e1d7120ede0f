"""``neurosim export TRACE.h5 --format nwb [-o FILE.nwb]`` (docs/design.md §6)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import ConfigError, Location

__all__ = ["add_parser", "cmd_export", "FORMATS"]

#: export formats and the extra each needs
FORMATS = {"nwb": "nwb"}


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``neurosim export`` on the CLI's sub-command parsers."""
    p = sub.add_parser(
        "export", help="write a trace in another format (NWB)",
        description="Write a trace as an NWB file: episodes as trials, group and connection "
                    "states and module datasets as time series (positions and headings a "
                    "module names as behaviour), events as events tables, the system YAML "
                    "and seed as metadata.")
    p.add_argument("trace", help="HDF5 trace file")
    p.add_argument("--format", required=True, choices=sorted(FORMATS), help="output format")
    p.add_argument("-o", "--output", metavar="FILE",
                   help="output file (default: the trace's name with the format's suffix)")


def cmd_export(args: argparse.Namespace) -> int:
    """Export a trace (``neurosim export``); exit 2 when the format's extra is missing."""
    try:
        from .nwb import export_nwb
    except ImportError as e:
        raise ConfigError(f"NWB export needs pynwb: pip install 'neurosim[{FORMATS['nwb']}]' "
                          f"({e})", Location(str(args.trace))) from None
    out = export_nwb(args.trace, args.output)
    print(f"{args.trace} -> {Path(out)}")
    return 0
