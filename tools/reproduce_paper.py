"""Reproduce the paper's three experiments over many seeds (``make reproduce``).

Runs experiment (a) landmark stability, (b) confidence recovery and (c) manipulation for every
seed through neurosim's dask driver (:func:`neurosim.sweep.run_jobs`: a LocalCluster of one
single-threaded worker process per core by default), then writes into ``OUT``:

* ``results.json``: every acceptance criterion of model.md §4 / §10.3 (a1-a6, b1-b2, c1-c7) with its
  value (median, IQR, share of seeds) and whether it holds, plus the run time;
* ``results.md``: the same as a table;
* the figures: Table I per seed (``a/table1.csv``), Fig. 6 surfaces and skewness (``a/``),
  Fig. 7 con(t) per θ (``b/``), Fig. 8 density maps and Fig. 9 normalised TRT (``c/``);
* ``<exp>/seed_<S>.json``: the per-seed metrics (a finished seed is not run again: an
  interrupted reproduction resumes), and the traces of every run under ``<exp>/traces/``;
* the failing seeds of every criterion a seed passes or fails by itself, each with its
  cause read from the seed's traces (``synthant.paper.<experiment>.causes``), and the number
  of failing seeds per cause class: in ``results.json`` (``failing`` of each experiment) and
  as a second table in ``results.md``.

``--report-only`` runs nothing: it rebuilds ``results.json``, ``results.md`` and the figures
from the per-seed JSON and traces already in ``--from`` (default: the output folder), e.g.
after a change to the criteria or the causes, or to report a reproduction kept read-only.

Usage::

    python tools/reproduce_paper.py                       # seeds 1-40, all three experiments
    python tools/reproduce_paper.py --seeds 1:4 --experiments a c -o /tmp/repro
    python tools/reproduce_paper.py --quick --seeds 1:2   # shortened protocols (seconds)
    python tools/reproduce_paper.py --report-only --from /tmp/repro -o /tmp/report
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import platform
import sys
import time
from pathlib import Path
from types import ModuleType
from typing import Any

from synthant.paper import causes as cause_table
from synthant.paper.legs import experiment

import neurosim
from neurosim.compiled.warm import warm_up
from neurosim.jsonio import write_json, write_text
from neurosim.sweep import Job, Outcome, parse_seeds, run_jobs
from neurosim.sweep.driver import default_workers

EXPERIMENTS = {"a": "landmark_stability", "b": "confidence_recovery", "c": "manipulation"}


def _module(key: str, part: str = "") -> ModuleType:
    """The experiment's package, or its module ``part`` (``acceptance``, ``causes``)."""
    return importlib.import_module(f"synthant.paper.{EXPERIMENTS[key]}"
                                   + (f".{part}" if part else ""))


def run_one(key: str, seed: int, outdir: str, quick: bool) -> dict[str, Any]:
    """Run one experiment for one seed (on a worker) and save its metrics as JSON."""
    t0 = time.perf_counter()
    m = _module(key).run_seed(seed, Path(outdir) / "traces", quick=quick)
    m["seconds"] = time.perf_counter() - t0
    write_json(Path(outdir) / f"seed_{seed}.json", m)
    return m


def _seed_file(out: Path, key: str, seed: int) -> Path:
    return out / key / f"seed_{seed}.json"


#: Seconds per seed of each experiment in the last 40-seed reproduction on two workers
#: (docs/reproduction/results.json): the expected durations before any seed of an experiment
#: has been measured in the output folder. (a) trains until every landmark is met and runs ten
#: tests, (b) runs fourteen legs, (c) one.
TYPICAL_SECONDS = {"a": 83.0, "b": 50.0, "c": 24.0}


def jobs(out: Path, keys: list[str], seeds: list[int], quick: bool) -> list[Job]:
    """One job per (experiment, seed), each with its expected duration, the longest first.

    The expected duration of an experiment is the median time of its seeds finished in
    ``out``, when some are; otherwise its :data:`TYPICAL_SECONDS`, scaled by how much faster or
    slower the measured experiments ran than their typical time (this machine, this version).
    The driver starts the longest jobs first, so the last to finish are short ones and both
    cores stay busy to the end.
    """
    measured = {k: _median([json.loads(f.read_text()).get("seconds")
                            for f in (out / k).glob("seed_*.json")]) for k in keys}
    ratios = [m / TYPICAL_SECONDS[k] for k, m in measured.items() if m is not None]
    scale = _median(ratios) or 1.0
    expected = {k: TYPICAL_SECONDS[k] * scale if m is None else m for k, m in measured.items()}
    order = sorted(keys, key=lambda k: -expected[k])
    return [Job(f"{k}-seed{s}", run_one, (k, s, str(out / k), quick), expected[k])
            for k in order for s in seeds]


def execute(out: Path, todo: list[Job], workers: int, progress: bool) -> list[Outcome]:
    """Run the jobs whose seed file is missing (an interrupted call resumes); their outcomes."""
    def done(job: Job) -> bool:
        return _seed_file(out, *job.args[:2]).exists()

    return run_jobs(todo, workers=workers, done=done, progress=progress, desc="reproduce",
                    unit="seed")


def failing(key: str, per_seed: list[dict[str, Any]], expdir: Path) -> dict[str, Any]:
    """The failing-seed table of one experiment: criterion -> seeds, cause counts, causes.

    Every criterion a seed passes or fails by itself (the experiment's ``seed_passes``,
    less its causes module's ``LEFT_OUT``) and some seed was evaluated in is listed, with no
    seeds when none fails; a seed's causes are read from its traces under ``expdir``.
    """
    passes, cmod = _module(key, "acceptance").seed_passes, _module(key, "causes")
    evaluated = [passes(m) for m in per_seed]
    order = [n for n in evaluated[0] if n not in cmod.LEFT_OUT
             and any(p[n] is not None for p in evaluated)]
    by_seed = {}
    for m in per_seed:
        traces = cmod.trace_paths(m, expdir)
        if all(p.exists() for p in traces):
            by_seed[m["seed"]] = cmod.causes(m, traces)
        else:  # the per-seed JSON without its traces: the seeds, not their causes
            by_seed[m["seed"]] = {n: "no trace to read the cause from"
                                  for n, ok in passes(m).items() if ok is False
                                  and n not in cmod.LEFT_OUT}
    return cause_table.table(by_seed, order)


def collect(src: Path, out: Path, keys: list[str], seeds: list[int]) -> dict[str, Any]:
    """Criteria, failing seeds and figures of every experiment from the per-seed JSON files.

    The per-seed files and traces are read from ``src``, the figures written under ``out``.
    """
    results: dict[str, Any] = {}
    for k in keys:
        per_seed = [json.loads(_seed_file(src, k, s).read_text()) for s in seeds
                    if _seed_file(src, k, s).exists()]
        if not per_seed:
            continue
        mod = _module(k)
        figs = mod.figures(per_seed, out / k)
        results[k] = {
            "experiment": EXPERIMENTS[k],
            "seeds": [m["seed"] for m in per_seed],
            "seconds_per_seed": _median([m.get("seconds") for m in per_seed]),
            "criteria": mod.criteria(per_seed),
            "failing": failing(k, per_seed, src / k),
            "figures": [str(Path(p).relative_to(out)) for p in figs],
        }
    return results


def seeds_found(src: Path, keys: list[str]) -> list[int]:
    """The seeds with a per-seed file of any of the experiments ``keys`` in ``src``."""
    return sorted({int(f.stem.split("_")[1]) for k in keys for f in (src / k).glob("seed_*.json")})


def _median(xs: list[float | None]) -> float | None:
    known = sorted(x for x in xs if x is not None)
    return known[len(known) // 2] if known else None


def _fmt(v: Any, depth: int = 0) -> str:
    """Short text of a criterion value: numbers to 3 digits, nested records to a few fields."""
    if isinstance(v, float):
        return f"{v:.3g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x, depth + 1) for x in v) + "]"
    if isinstance(v, dict):
        items = list(v.items())
        if depth:  # a nested record: its scalar fields only, at most three
            items = [(k, x) for k, x in items if isinstance(x, (int, float, bool))][:3]
        return ("(" if depth else "") + ", ".join(
            f"{k}: {_fmt(x, depth + 1)}" for k, x in items) + (")" if depth else "")
    return str(v)


def markdown(results: dict[str, Any]) -> str:
    """The criteria and the failing-seed table as Markdown."""
    lines = ["| criterion | statement | value (median) | IQR | share of seeds | holds |",
             "|---|---|---|---|---|---|"]
    for res in results["experiments"].values():
        for name, c in res["criteria"].items():
            iqr = c.get("iqr")
            lines.append(f"| {name} | {c['what']} | {_fmt(c['value'])} | "
                         f"{_fmt(iqr) if iqr else ''} | {_fmt(c.get('share', ''))} | "
                         f"{'—' if c['holds'] is None else ('yes' if c['holds'] else 'no')} |")
    return "\n".join(lines) + "\n" + failing_markdown(results)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def failing_markdown(results: dict[str, Any]) -> str:
    """The failing seeds of every criterion with their causes, as a Markdown table."""
    lines = ["", "## Failing seeds", "",
             "Every criterion a seed passes or fails by itself, the seeds that fail it and why, "
             "read from their traces. A cause is a class (counted) and this seed's specifics "
             "after the colon. b1 is `b1[low_confidence/dwell]`; the original c6 fractions, "
             "replaced by c6t (§10.3), are not explained. d is eq. 12's discrepancy (a "
             "fraction of the arena's diagonal).", "",
             "| criterion | failing seeds | cause counts | per-seed causes |", "|---|---|---|---|"]
    for res in results["experiments"].values():
        for name, row in res.get("failing", {}).items():
            seeds = row["seeds"]
            counts = "<br>".join(f"{n} × {_cell(k)}" for k, n in row["counts"].items())
            per = "<br>".join(f"{s}: {_cell(t)}" for s, t in row["causes"].items())
            lines.append(f"| {name} | {', '.join(map(str, seeds)) if seeds else 'none'} "
                         f"({len(seeds)} of {len(res['seeds'])}) | {counts} | {per} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", default=None, help="seeds: A:B (A <= seed < B, as for "
                    "neurosim sweep), a seed, or a comma list; default 1:41, the 40 seeds 1-40 "
                    "(docs/model.md §10.3: >= 40); with --report-only, every seed found")
    ap.add_argument("--experiments", nargs="+", choices=sorted(EXPERIMENTS), default=["a", "b",
                                                                                      "c"])
    ap.add_argument("--workers", type=int, default=default_workers(),
                    help="dask worker processes (0: run in this process); default: the cores")
    ap.add_argument("--quick", action="store_true", help="shortened protocols (tests)")
    ap.add_argument("-o", "--output", default="results", help="output folder (default results/)")
    ap.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    ap.add_argument("--report-only", action="store_true", help="run nothing: rebuild the "
                    "results and figures from the per-seed JSON and traces in --from")
    ap.add_argument("--from", dest="source", default=None, metavar="DIR",
                    help="with --report-only: the reproduction to report (default: -o)")
    args = ap.parse_args(argv)
    out = Path(args.output)
    if args.report_only:
        return report_only(Path(args.source or out), out, args.experiments, args.seeds,
                           args.quiet)
    if args.source is not None:
        ap.error("--from needs --report-only")
    seeds = parse_seeds(args.seeds or "1:41")
    for k in args.experiments:
        (out / k / "traces").mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    for k in args.experiments:  # compiled here once, so the workers only load the kernels
        warm_up(neurosim.load(experiment(EXPERIMENTS[k])))
    outcomes = execute(out, jobs(out, args.experiments, seeds, args.quick), args.workers,
                       not args.quiet)
    errors = [f"{o.job.args[0]} seed {o.job.args[1]}: {o.error}" for o in outcomes if not o.ok]
    wall = time.perf_counter() - t0
    results = {
        "seeds": seeds, "quick": args.quick, "workers": args.workers,
        "wall_seconds_this_call": wall, "runs_this_call": len(outcomes),
        "machine": {"cpu": platform.processor() or platform.machine(),
                    "cores": os.cpu_count(), "python": platform.python_version()},
        "errors": errors,
        "experiments": collect(out, out, args.experiments, seeds),
    }
    write_json(out / "results.json", results)
    write_text(out / "results.md", markdown(results))
    if not args.quiet:
        print(markdown(results))
        print(f"{len(outcomes)} runs in {wall:.0f} s; results in {out / 'results.json'}")
    for e in errors:
        print(f"error: {e}", file=sys.stderr)
    return 1 if errors else 0


def report_only(src: Path, out: Path, keys: list[str], seeds_arg: str | None,
                quiet: bool) -> int:
    """Rebuild ``out``'s results and figures from the reproduction in ``src`` (runs nothing).

    The run's own facts (seeds asked for, workers, wall time, machine, errors) are kept from
    ``src/results.json`` when there is one; ``report_source`` names ``src``.
    """
    seeds = parse_seeds(seeds_arg) if seeds_arg else seeds_found(src, keys)
    if not seeds:
        print(f"error: no per-seed results under {src}", file=sys.stderr)
        return 2
    prev = src / "results.json"
    results = json.loads(prev.read_text()) if prev.exists() else {"seeds": seeds}
    results.update(report_source=str(src), experiments=collect(src, out, keys, seeds))
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "results.json", results)
    write_text(out / "results.md", markdown(results))
    if not quiet:
        print(markdown(results))
        print(f"results of {len(seeds)} seeds from {src} in {out / 'results.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
