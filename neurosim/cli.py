"""The ``neurosim`` command line (docs/design.md §6).

Exit codes: 0 success, 2 bad input (config, usage, unreadable file), 1 a failure during the run.
Errors are one clear message; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import traceback
from collections import Counter
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import export, view
from .errors import ConfigError, NeurosimError, SimulationError
from .record import repair

if TYPE_CHECKING:  # pragma: no cover
    from .spec.schema import SystemSpec

log = logging.getLogger("neurosim")

EPILOG = """examples:
  neurosim run systems/synthant.yaml -o traces/ant.h5 --seed 3
  neurosim run systems/examples/wta_ring.yaml --set ticks=500 --set seed=2
  neurosim validate systems/synthant.yaml
  neurosim schedule systems/synthant.yaml
  neurosim inspect traces/ant.h5
  neurosim plot traces/ant.h5 --kind trajectory
  neurosim import-iqr Lego.iqr -o lego.yaml
  neurosim export traces/ant.h5 --format nwb -o ant.nwb
  neurosim view systems/synthant.yaml
  neurosim repair traces/ant.h5

exit codes: 0 success, 2 bad input (config, usage, unreadable file), 1 failure during a run.
"""


def system_arguments(p: argparse.ArgumentParser, file_help: str = "system YAML file") -> None:
    """Add the arguments every command that builds a system takes (run, validate, view, ...)."""
    p.add_argument("file", help=file_help)
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a key before validation, e.g. --set seed=3 or "
                        "--set connections.avoid.synapse.weight=0.5 (repeatable)")
    p.add_argument("--backend", choices=("numpy", "compiled"),
                   help="how ticks are computed: compiled (numba kernels; the default when "
                        "numba is installed) or numpy (the reference); same as --set backend=...")
    p.add_argument("--threads", type=int, metavar="N",
                   help="threads for the compiled backend's large connections (default 1; the "
                        "results do not change); same as --set threads=N")


def parser() -> argparse.ArgumentParser:
    """Return the argument parser (exposed for the docs and tests)."""
    ap = argparse.ArgumentParser(
        prog="neurosim", description="IQR-style rate-coded neural simulator.", epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    ap.add_argument("--version", action="version", version=f"neurosim {_version()}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("run", help="run a system and write an HDF5 trace",
                       description="Run a system and record its trace to HDF5 while it runs.")
    system_arguments(p)
    p.add_argument("-o", "--output", metavar="TRACE.h5",
                   help="trace file (default: traces/<system file stem>.h5)")
    p.add_argument("--ticks", type=int, metavar="N", help="run length in ticks")
    p.add_argument("--seed", type=int, metavar="S", help="system seed")
    p.add_argument("--no-trace", action="store_true", help="run without writing a trace")
    p.add_argument("--checkpoint", metavar="FILE", help="save the final state to FILE")
    p.add_argument("--restore", metavar="FILE", help="continue from a checkpoint FILE")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")

    p = sub.add_parser("validate", help="check a system file (exit 0, or 2 with FILE:LINE:COL)",
                       description="Validate and build a system without running it.")
    system_arguments(p)
    p.add_argument("--print", action="store_true", help="print the resolved YAML")

    p = sub.add_parser("schedule", help="print the resolved per-tick order of one cycle")
    system_arguments(p)

    p = sub.add_parser("inspect", help="what is in a trace: groups, shapes, ticks, episodes")
    p.add_argument("trace", help="HDF5 trace file")

    from . import iqr, plot, sweep

    plot.add_parser(sub)
    sweep.add_parser(sub)
    iqr.add_parser(sub)
    export.add_parser(sub)
    view.add_parser(sub)
    repair.add_parser(sub)
    return ap


def _version() -> str:
    from . import __version__

    return __version__


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    ap = parser()
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        return COMMANDS[args.command](args)
    except ConfigError as exc:
        if args.debug:
            traceback.print_exc()
        print(str(exc), file=sys.stderr)
        return 2
    except SimulationError as exc:
        if args.debug:
            traceback.print_exc()
        print(f"run failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except NeurosimError as exc:
        if args.debug:
            traceback.print_exc()
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except Exception as exc:  # a bug or a module failing mid-run: exit 1, say where to look
        if args.debug:
            traceback.print_exc()
        print(f"run failed: {type(exc).__name__}: {exc} (rerun with --debug for the traceback)",
              file=sys.stderr)
        return 1


def _load(args: argparse.Namespace, **kw: Any) -> SystemSpec:
    from .compiled import HAVE_NUMBA, NO_NUMBA_NOTICE
    from .spec import load

    overrides = list(args.overrides)
    if args.backend:
        overrides.append(f"backend={args.backend}")
    if args.threads is not None:
        overrides.append(f"threads={args.threads}")
    spec = load(args.file, overrides, **kw)
    if not (HAVE_NUMBA or spec.backend or os.environ.get("NEUROSIM_BACKEND")):
        print(NO_NUMBA_NOTICE, file=sys.stderr)  # the default fell back to numpy: say so, once
    return spec


def cmd_run(args: argparse.Namespace) -> int:
    """Run a system, writing its trace (``neurosim run``)."""
    from .runner import run

    spec = _load(args, seed=args.seed, ticks=args.ticks)
    out = None
    if not args.no_trace:
        if args.output:  # its directory must exist: run() checks it before the build
            out = Path(args.output)
        else:
            out = Path("traces") / (Path(args.file).stem + ".h5")
            out.parent.mkdir(parents=True, exist_ok=True)  # the default directory is made
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=spec.run_ticks, unit="tick", desc=spec.name, disable=None,
                   dynamic_ncols=True)
    try:
        sim = run(spec, out, progress=None if bar is None else _advance(bar),
                  checkpoint=args.checkpoint, restore=args.restore)
    finally:
        if bar is not None:
            bar.close()
    if not args.quiet:
        where = f" -> {out}" if out else ""
        print(f"{spec.name}: {sim.tick} ticks, {episode_summary(e[3] for e in sim.episodes)}"
              f"{where}")
        if len(sim.episodes) > 1:  # how long each run took shows what the system learned
            print(episode_durations(sim.episodes, spec.dt))
        if out:
            print(f"inspect: neurosim inspect {out}; plot: neurosim plot {out} --kind KIND "
                  "(neurosim plot --help lists the kinds)")
    return 0


def episode_durations(episodes: Iterable[tuple[int, int, int, str]], dt: float) -> str:
    """Return each episode's duration in seconds: ``"duration per episode (s): 77.2 16.4 ..."``.

    An episode runs from its ``start_tick`` to its ``end_tick`` inclusive.
    """
    return "duration per episode (s): " + " ".join(f"{(end - start + 1) * dt:.1f}"
                                    for _, start, end, _ in episodes)


def _advance(bar: Any) -> Callable[[int], None]:
    """Return the progress callback that moves the tqdm ``bar`` on by a number of ticks."""

    def advance(ticks: int) -> None:
        bar.update(ticks)

    return advance


def episode_summary(outcomes: Iterable[str]) -> str:
    """Count episodes by the outcome their modules reported: ``"12 episodes: 10 goal, 2 timeout"``.

    The most frequent outcome comes first (ties by name); no episode gives ``"0 episodes"``.
    """
    counts = Counter(outcomes)
    n = sum(counts.values())
    text = f"{n} episode{'' if n == 1 else 's'}"
    if counts:
        text += ": " + ", ".join(f"{k} {outcome}" for outcome, k in
                                 sorted(counts.items(), key=lambda item: (-item[1], item[0])))
    return text


def cmd_validate(args: argparse.Namespace) -> int:
    """Check a system file and print a summary or the resolved YAML (``neurosim validate``)."""
    from .build import build
    from .build.estimate import estimate, format_bytes
    from .spec import dump

    spec = _load(args)
    built = build(spec)  # refuses, before allocating, what would not fit
    if args.print:
        print(dump(spec), end="")
    else:
        n_syn = sum(c.n for c in built.connections.values())
        print(f"{args.file}: ok ({len(built.groups)} groups, {built.n_cells:,} cells, "
              f"{len(built.connections)} connections, {n_syn:,} synapses, "
              f"{len(built.modules)} modules, ~{format_bytes(estimate(spec).total)})")
    return 0


def cmd_schedule(args: argparse.Namespace) -> int:
    """Print one cycle of the operation list the simulator runs (``neurosim schedule``)."""
    from .build import build
    from .schedule import format_schedule
    from .simulator import Simulator

    spec = _load(args)
    print(format_schedule(spec.name, Simulator(build(spec)).ops))
    return 0


def cmd_inspect(args: argparse.Namespace) -> int:
    """Print a summary of a trace file (``neurosim inspect``)."""
    from .trace import Trace

    with Trace(args.trace) as tr:
        print(tr.summary())
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    """Plot a trace (``neurosim plot``)."""
    from . import plot

    return plot.cmd_plot(args)


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run seeds x parameter values on dask.distributed (``neurosim sweep``)."""
    from . import sweep

    return sweep.cmd_sweep(args)


def cmd_import_iqr(args: argparse.Namespace) -> int:
    """Import an IQR system file (``neurosim import-iqr``)."""
    from . import iqr

    return iqr.cmd_import(args)


COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    "run": cmd_run, "validate": cmd_validate, "schedule": cmd_schedule, "inspect": cmd_inspect,
    "plot": cmd_plot, "sweep": cmd_sweep, "import-iqr": cmd_import_iqr,
    "export": export.cmd_export, "view": view.cmd_view, "repair": repair.cmd_repair}
