"""Reproduce the paper's three experiments over many seeds (``make reproduce``).

Runs experiment (a) landmark stability, (b) confidence recovery and (c) manipulation for every
seed on a dask LocalCluster (one single-threaded worker process per core by default), then
writes into ``OUT``:

* ``results.json``: every acceptance criterion of spec §4 / §10.3 (a1-a6, b1-b2, c1-c7) with its
  value (median, IQR, share of seeds) and whether it holds, plus the run time;
* ``results.md``: the same as a table;
* the figures: Table I per seed (``a/table1.csv``), Fig. 6 surfaces and skewness (``a/``),
  Fig. 7 con(t) per θ (``b/``), Fig. 8 density maps and Fig. 9 normalised TRT (``c/``);
* ``<exp>/seed_<S>.json``: the per-seed metrics (a finished seed is not run again: an
  interrupted reproduction resumes), and the traces of every run under ``<exp>/traces/``.

Usage::

    python tools/reproduce_paper.py                       # seeds 1-40, all three experiments
    python tools/reproduce_paper.py --seeds 1:4 --experiments a c -o /tmp/repro
    python tools/reproduce_paper.py --quick --seeds 1:2   # shortened protocols (seconds)
"""

from __future__ import annotations

import argparse
import importlib
import json
import logging
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

EXPERIMENTS = {"a": "landmark_stability", "b": "confidence_recovery", "c": "manipulation"}


def _module(key: str):
    return importlib.import_module(f"synthant.paper.{EXPERIMENTS[key]}")


def run_one(key: str, seed: int, outdir: str, quick: bool) -> dict[str, Any]:
    """Run one experiment for one seed (on a worker) and save its metrics as JSON."""
    t0 = time.perf_counter()
    m = _module(key).run_seed(seed, Path(outdir) / "traces", quick=quick)
    m["seconds"] = time.perf_counter() - t0
    path = Path(outdir) / f"seed_{seed}.json"
    tmp = path.with_suffix(".json.part")
    tmp.write_text(json.dumps(m, indent=1, default=_jsonable))
    os.replace(tmp, path)
    return m


def _jsonable(x: Any) -> Any:
    import numpy as np

    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    return str(x)


def _pending(out: Path, keys: list[str], seeds: list[int]) -> list[tuple[str, int]]:
    return [(k, s) for k in keys for s in seeds
            if not (out / k / f"seed_{s}.json").exists()]


def execute(out: Path, todo: list[tuple[str, int]], workers: int, quick: bool,
            progress: bool) -> list[str]:
    """Run the (experiment, seed) pairs ``todo``; return the error messages of failed ones."""
    from tqdm import tqdm

    errors: list[str] = []
    bar = tqdm(total=len(todo), unit="seed", desc="reproduce", disable=None if progress else True)
    if workers == 0:  # in this process (debugging, tests)
        for k, s in todo:
            try:
                run_one(k, s, str(out / k), quick)
            except Exception as exc:  # noqa: BLE001 - reported, the others go on
                errors.append(f"{k} seed {s}: {type(exc).__name__}: {exc}")
            bar.update()
        bar.close()
        return errors
    from distributed import Client, LocalCluster, as_completed

    logging.getLogger("distributed").setLevel(logging.WARNING)
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        # the slowest experiment first, so that the cores stay busy to the end
        order = sorted(todo, key=lambda ks: "acb".index(ks[0]))
        futs = {client.submit(run_one, k, s, str(out / k), quick, pure=False): (k, s)
                for k, s in order}
        for fut in as_completed(futs):
            k, s = futs[fut]
            try:
                fut.result()
            except Exception as exc:  # noqa: BLE001
                errors.append(f"{k} seed {s}: {type(exc).__name__}: {exc}")
            bar.update()
    bar.close()
    return errors


def collect(out: Path, keys: list[str], seeds: list[int]) -> dict[str, Any]:
    """Criteria and figures of every experiment from the per-seed JSON files."""
    results: dict[str, Any] = {}
    for k in keys:
        per_seed = [json.loads((out / k / f"seed_{s}.json").read_text()) for s in seeds
                    if (out / k / f"seed_{s}.json").exists()]
        if not per_seed:
            continue
        mod = _module(k)
        figs = mod.figures(per_seed, out / k)
        results[k] = {
            "experiment": EXPERIMENTS[k],
            "seeds": [m["seed"] for m in per_seed],
            "seconds_per_seed": _median([m.get("seconds") for m in per_seed]),
            "criteria": mod.criteria(per_seed),
            "figures": [str(Path(p).relative_to(out)) for p in figs],
        }
    return results


def _median(xs) -> float | None:
    xs = sorted(x for x in xs if x is not None)
    return xs[len(xs) // 2] if xs else None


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
    """The criteria as a Markdown table."""
    lines = ["| criterion | statement | value (median) | IQR | share of seeds | holds |",
             "|---|---|---|---|---|---|"]
    for res in results["experiments"].values():
        for name, c in res["criteria"].items():
            iqr = c.get("iqr")
            lines.append(f"| {name} | {c['what']} | {_fmt(c['value'])} | "
                         f"{_fmt(iqr) if iqr else ''} | {_fmt(c.get('share', ''))} | "
                         f"{'—' if c['holds'] is None else ('yes' if c['holds'] else 'no')} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    from neurosim.sweep import parse_seeds

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", default="1:41", help="seeds: A:B (A <= seed < B, as for "
                    "neurosim sweep), a seed, or a comma list; default 1:41, the 40 seeds 1-40 "
                    "(spec §10.3: >= 40)")
    ap.add_argument("--experiments", nargs="+", choices=sorted(EXPERIMENTS), default=["a", "b",
                                                                                      "c"])
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                    help="dask worker processes (0: run in this process)")
    ap.add_argument("--quick", action="store_true", help="shortened protocols (tests)")
    ap.add_argument("-o", "--output", default="results", help="output folder (default results/)")
    ap.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    seeds = parse_seeds(args.seeds)
    out = Path(args.output)
    for k in args.experiments:
        (out / k / "traces").mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    todo = _pending(out, args.experiments, seeds)
    errors = execute(out, todo, args.workers, args.quick, not args.quiet)
    wall = time.perf_counter() - t0
    results = {
        "seeds": seeds, "quick": args.quick, "workers": args.workers,
        "wall_seconds_this_call": wall, "runs_this_call": len(todo),
        "machine": {"cpu": platform.processor() or platform.machine(),
                    "cores": os.cpu_count(), "python": platform.python_version()},
        "errors": errors,
        "experiments": collect(out, args.experiments, seeds),
    }
    (out / "results.json").write_text(json.dumps(results, indent=1, default=_jsonable) + "\n")
    (out / "results.md").write_text(markdown(results))
    if not args.quiet:
        print(markdown(results))
        print(f"{len(todo)} runs in {wall:.0f} s; results in {out / 'results.json'}")
    for e in errors:
        print(f"error: {e}", file=sys.stderr)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
