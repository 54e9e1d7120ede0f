"""The ``neurosim sweep`` command: its options, help text and exit codes."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from .plan import parse_grid
from .runs import SUMMARY, sweep

__all__ = ["add_parser", "cmd_sweep"]

EPILOG = """examples:
  neurosim sweep systems/synthant.yaml --seeds 0:8 --set episodes.count=2 -o sweeps/ant
  neurosim sweep systems/examples/wta_ring.yaml --seeds 0:4 --set ticks=200 \\
      --set connections.0.synapse.weight=0.5,1.0 --workers 2 -o sweeps/ring
  neurosim sweep systems/synthant.yaml --seeds 1,5,9 --scheduler tcp://10.0.0.5:8786 -o /shared/out

--seeds A:B is A <= seed < B; also 7 or 1,4,10:12. --set KEY=V1,V2 sweeps KEY (values are YAML,
split on commas outside brackets and quotes: a=[1,2] is one list); a single value is fixed.
Rerunning the same command resumes: finished runs (trace with status complete) are kept.
A run whose worker dies is started again on another worker (up to 3 times).
exit codes: 0 all runs complete, 1 a run failed, 2 bad input (nothing was run).
"""



def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand to ``neurosim``'s subparsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``ArgumentParser.add_subparsers`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The ``sweep`` parser.
    """
    p = subparsers.add_parser(
        "sweep", help="run seeds x parameter values on dask.distributed, one trace per run",
        description="Run every seed x parameter combination of a system in parallel "
                    "(dask.distributed), one trace per run plus DIR/summary.json. Rerunning "
                    "the same command resumes an interrupted sweep.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", help="system YAML file")
    p.add_argument("--seeds", required=True, metavar="A:B",
                   help="seeds: A:B is A <= seed < B; also 7 or 1,4,10:12")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=V1,V2",
                   help="sweep KEY over YAML values (commas outside brackets/quotes split: "
                        "a=[1,2] is one list); one value is a fixed override (repeatable: "
                        "the Cartesian product)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, metavar="N",
                   help="local worker processes, one thread each (default: number of cores)")
    g.add_argument("--scheduler", metavar="ADDRESS",
                   help="use an existing dask cluster, e.g. tcp://host:8786")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="output directory")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary line")
    return p


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run ``neurosim sweep``; return the exit code (0, or 1 if a run failed).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        0 when every run is complete, 1 when one failed.
    """
    summary = sweep(args.file, args.seeds, parse_grid(args.overrides), args.output,
                    workers=args.workers, scheduler=args.scheduler, progress=not args.quiet)
    for r in summary["runs"]:
        if r["status"] == "failed":
            print(f"run failed: {r['name']}: {r['error']}", file=sys.stderr)
    if not args.quiet:
        print(f"{summary['system']['name']}: {summary['runs_total']} run(s) "
              f"({summary['submitted']} run, {summary['reused']} already finished): "
              f"{summary['complete']} complete, {summary['failed']} failed"
              + (f", {summary['retried']} retried after a worker died" if summary["retried"]
                 else "")
              + f" -> {Path(args.output) / SUMMARY}")
    return 1 if summary["failed"] else 0
