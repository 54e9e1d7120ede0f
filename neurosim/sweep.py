"""Parameter sweeps on ``dask.distributed``: ``neurosim sweep FILE --seeds A:B --set KEY=V1,V2``.

Every seed × parameter combination is one run of :func:`neurosim.runner.run`, executed in a
worker of a dask cluster (a :class:`distributed.LocalCluster` of single-threaded worker
processes, or an existing cluster given by its scheduler address). Each run writes one trace
into the output directory, named after its seed and swept values
(``seed0007__episodes.count=3.h5``), and ``summary.json`` there lists every run.

Grammar of the command line:

``--seeds``
    ``A:B`` is the half-open range A ≤ seed < B; also a single seed (``7``) or a comma list of
    seeds and ranges (``1,4,10:12``).
``--set KEY=V1,V2,...``
    Sweeps ``KEY`` over the values, each parsed as YAML. The text is split on commas that are
    outside brackets (``[]``, ``{}``) and quotes, so ``--set a=[1,2]`` is the one list value
    ``[1, 2]``, ``--set a=[1,2],[3]`` the two values ``[1, 2]`` and ``[3]``, and a string with a
    comma is quoted: ``--set 'name="a,b"'``. Several ``--set`` give their Cartesian product; a
    ``--set`` with one value is a fixed override (applied to every run, not in the file names).

Every combination is validated (and built once, with the first seed) before anything is
submitted, so a configuration error stops the sweep with ``FILE:LINE:COL`` before any run starts.

Resuming: a run is finished when its trace exists with the root attribute
``status == "complete"`` and was made from the same resolved system (its ``system_yaml`` and
``seed`` attributes match). Runs write to ``NAME.h5.part`` and rename it to ``NAME.h5`` when
they end, so a run killed midway never looks finished; rerunning the same command computes only
the runs that are not finished. A failed run's trace (``status == "failed"``, rows up to the
failure) is kept under its name and recomputed on the next sweep.

With ``--scheduler``, the workers must have neurosim and the system's plugins installed and see
the system file and the output directory under the same paths (a shared filesystem).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import hashlib
import itertools
import json
import logging
import os
import re
import time
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .errors import ConfigError, Location

__all__ = [
    "add_parser",
    "cmd_sweep",
    "parse_grid",
    "parse_seeds",
    "plan",
    "run_one",
    "split_values",
    "sweep",
]

SUMMARY = "summary.json"
PART = ".part"
INSTALL_HINT = "sweeping needs dask.distributed: pip install 'neurosim[sweep]'"

EPILOG = """examples:
  neurosim sweep systems/synthant.yaml --seeds 0:8 --set episodes.count=2 -o sweeps/ant
  neurosim sweep systems/examples/wta_ring.yaml --seeds 0:4 --set ticks=200 \\
      --set connections.0.synapse.weight=0.5,1.0 --workers 2 -o sweeps/ring
  neurosim sweep systems/synthant.yaml --seeds 1,5,9 --scheduler tcp://10.0.0.5:8786 -o /shared/out

--seeds A:B is A <= seed < B; also 7 or 1,4,10:12. --set KEY=V1,V2 sweeps KEY (values are YAML,
split on commas outside brackets and quotes: a=[1,2] is one list); a single value is fixed.
Rerunning the same command resumes: finished runs (trace with status complete) are kept.
exit codes: 0 all runs complete, 1 a run failed, 2 bad input (nothing was run).
"""


# ------------------------------------------------------------------------------ parsing


def parse_seeds(text: str | int | Iterable[int]) -> list[int]:
    """Parse a seed selection: ``A:B`` (A ≤ seed < B), ``7``, or a comma list of those.

    Parameters
    ----------
    text : str, int or iterable of int
        The ``--seeds`` text; an int or an iterable of ints is taken as is.

    Returns
    -------
    list of int
        The seeds, in the given order, without repeats.

    Raises
    ------
    ConfigError
        For a malformed, negative or empty selection.
    """
    where = Location(f"<command line> --seeds {text}")
    if isinstance(text, int) and not isinstance(text, bool):
        items: list[int] = [text]
    elif isinstance(text, str):
        items = []
        for part in text.split(","):
            part = part.strip()
            m = re.fullmatch(r"(\d+)\s*:\s*(\d+)|(\d+)", part)
            if m is None:
                raise ConfigError(f"bad seed selection '{part}': expected A:B (A <= seed < B), "
                                  "a seed, or a comma list of those", where)
            if m.group(3) is not None:
                items.append(int(m.group(3)))
            else:
                a, b = int(m.group(1)), int(m.group(2))
                if b <= a:
                    raise ConfigError(f"empty seed range {a}:{b} (A:B means A <= seed < B)",
                                      where)
                items.extend(range(a, b))
    else:
        items = list(text)
        if any(not isinstance(s, int) or isinstance(s, bool) or s < 0 for s in items):
            raise ConfigError("seeds must be non-negative integers", where)
    if not items:
        raise ConfigError("no seeds given", where)
    return list(dict.fromkeys(items))


def split_values(text: str) -> list[str]:
    """Split the value part of ``--set KEY=V1,V2`` on commas outside brackets and quotes.

    Parameters
    ----------
    text : str
        The text after ``=``.

    Returns
    -------
    list of str
        The value texts (stripped). ``"[1,2],[3]"`` gives ``["[1,2]", "[3]"]``; ``"a"`` gives
        ``["a"]``; ``""`` gives ``[""]``.
    """
    values, depth, quote, start = [], 0, None, 0
    for i, ch in enumerate(text):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth = max(0, depth - 1)
        elif ch == "," and depth == 0:
            values.append(text[start:i].strip())
            start = i + 1
    values.append(text[start:].strip())
    return values


def parse_grid(sets: Sequence[str]) -> dict[str, list[str]]:
    """Parse ``--set KEY=V1,V2`` options into ``{KEY: [value text, ...]}``.

    Parameters
    ----------
    sets : sequence of str
        The ``--set`` texts, in order.

    Returns
    -------
    dict
        Key to the list of its YAML value texts, in the order given (one value: fixed).

    Raises
    ------
    ConfigError
        For a text without ``=``, an empty value in a list, a key given twice, a repeated
        value, or a ``seed`` key (use ``--seeds``).
    """
    grid: dict[str, list[str]] = {}
    for text in sets:
        where = Location(f"<command line> --set {text}")
        if "=" not in text:
            raise ConfigError("a sweep override must look like KEY=VALUE or KEY=V1,V2", where)
        key, value = text.split("=", 1)
        key = key.strip()
        if key == "seed":
            raise ConfigError("sweep seeds with --seeds, not --set seed=...", where)
        if key in grid:
            raise ConfigError(f"key '{key}' is given twice; list its values in one --set "
                              "(KEY=V1,V2)", where)
        values = split_values(value)
        if len(values) > 1 and any(v == "" for v in values):
            raise ConfigError("empty value in a list of values", where)
        if len(set(values)) != len(values):
            raise ConfigError("a value is repeated", where)
        grid[key] = values
    return grid


def _grid_texts(grid: Mapping[str, Any] | Sequence[str] | None) -> dict[str, list[str]]:
    """Normalise the Python API's grid to ``{KEY: [YAML text, ...]}``."""
    if grid is None:
        return {}
    if not isinstance(grid, Mapping):
        return parse_grid(list(grid))
    out: dict[str, list[str]] = {}
    for key, values in grid.items():
        if isinstance(values, str) or not isinstance(values, Sequence):
            values = [values]
        texts = [v if isinstance(v, str) else json.dumps(v) for v in values]
        if key == "seed":
            raise ConfigError("sweep seeds with the seeds argument, not a 'seed' grid key")
        if not texts or len(set(texts)) != len(texts):
            raise ConfigError(f"grid key '{key}': give one or more distinct values")
        out[key] = texts
    return out


# ------------------------------------------------------------------------------ the plan


def _safe(text: str) -> str:
    """Turn a value text into a file-name fragment (no separators, spaces or odd characters)."""
    text = re.sub(r"\s*,\s*", ",", text.strip())
    return re.sub(r"[^A-Za-z0-9._+\-=,\[\]{}]+", "_", text) or "_"


def plan(seeds: Sequence[int], grid: Mapping[str, Sequence[str]]) -> list[dict[str, Any]]:
    """List the runs of a sweep: every seed × every combination of the grid's values.

    Parameters
    ----------
    seeds : sequence of int
        The seeds.
    grid : mapping
        ``{KEY: [YAML value text, ...]}`` as from :func:`parse_grid`.

    Returns
    -------
    list of dict
        Per run, in submission order (seed-major): ``name`` (file stem, unique), ``seed``,
        ``combo`` (index of the parameter combination), ``values`` (``{KEY: TEXT}``) and
        ``overrides`` (the same as ``KEY=TEXT`` strings).
    """
    keys = list(grid)
    swept = [k for k in keys if len(grid[k]) > 1]
    combos = list(itertools.product(*(grid[k] for k in keys)))
    runs = []
    for seed in seeds:
        for ci, combo in enumerate(combos):
            values = dict(zip(keys, combo, strict=True))
            name = "__".join([f"seed{seed:04d}"] + [f"{k}={_safe(values[k])}" for k in swept])
            runs.append({"name": name, "seed": seed, "combo": ci, "values": values,
                         "overrides": [f"{k}={v}" for k, v in values.items()]})
    names = Counter(r["name"] for r in runs)
    for r in runs:  # sanitising may map distinct values to one name (or a name may be long)
        if names[r["name"]] > 1 or len(r["name"]) > 180:
            digest = hashlib.sha1("\n".join(r["overrides"]).encode()).hexdigest()[:8]
            r["name"] = f"{r['name'][:160]}~{digest}"
    return runs


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="milliseconds")


def _trace_info(path: Path) -> dict[str, Any]:
    """Status, ticks and episode outcomes from a trace's root attributes and ``/episodes``."""
    from .trace import Trace

    try:
        with Trace(path) as tr:
            attrs, episodes = tr.attrs, tr.episodes
    except Exception:  # an unreadable file is simply not finished
        return {}
    outcomes = Counter(e["outcome"] for e in episodes)
    return {"status": attrs.get("status"), "seed": attrs.get("seed"),
            "system_yaml": attrs.get("system_yaml"), "ticks_run": attrs.get("ticks_run"),
            "episodes": {"count": len(episodes), "outcomes": dict(sorted(outcomes.items()))}}


def _error_message(exc: BaseException) -> str:
    from .errors import NeurosimError

    return str(exc) if isinstance(exc, NeurosimError) else f"{type(exc).__name__}: {exc}"


def run_one(path: str, seed: int, overrides: list[str], out: str) -> dict[str, Any]:
    """Run one sweep point (in a worker) and return its summary record.

    Loads the system (which imports its plugins in the worker), runs it into ``out + ".part"``
    and renames that to ``out`` when the run ends, complete or failed. Never raises for a
    failing run: the error is in the record.

    Parameters
    ----------
    path : str
        The system file (as the worker sees it).
    seed : int
        The run's seed.
    overrides : list of str
        ``KEY=VALUE`` overrides.
    out : str
        The trace file.

    Returns
    -------
    dict
        ``status`` (complete | failed), ``error``, ``wall_time`` (s), ``ticks_run``,
        ``episodes`` (``count`` and ``outcomes``), ``started``, ``finished``, ``trace``
        (``None`` if the run failed before its trace was created).
    """
    from .runner import run
    from .spec.load import load

    final = Path(out)
    part = final.with_name(final.name + PART)
    started, t0 = _now(), time.perf_counter()
    status, error = "complete", None
    try:
        part.unlink(missing_ok=True)
        run(load(path, overrides, seed=seed), part)
    except Exception as exc:
        status, error = "failed", _error_message(exc)
    wall = time.perf_counter() - t0
    info = _trace_info(part) if part.exists() else {}
    if part.exists():
        os.replace(part, final)
    elif status == "failed":  # no trace: a stale one from an earlier sweep would mislead
        final.unlink(missing_ok=True)
    if status == "complete" and info.get("status") != "complete":
        status, error = "failed", f"trace not complete (status {info.get('status')!r})"
    return {"status": status, "error": error, "wall_time": round(wall, 4),
            "ticks_run": info.get("ticks_run"),
            "episodes": info.get("episodes", {"count": 0, "outcomes": {}}),
            "started": started, "finished": _now(),
            "trace": final.name if final.exists() else None}


# ------------------------------------------------------------------------------ the sweep


def _validate(path: str, runs: list[dict], seed: int) -> dict[int, Any]:
    """Load and build every parameter combination once (with ``seed``); return the specs."""
    from .build import build
    from .spec.load import load

    specs: dict[int, Any] = {}
    for r in runs:
        if r["combo"] not in specs:
            spec = load(path, r["overrides"], seed=seed)
            build(spec)  # build-time errors (shapes, ports) are config errors too
            specs[r["combo"]] = spec
    return specs


def _finished(trace: Path, seed: int, expected_yaml: str) -> dict[str, Any] | None:
    """Return the trace's info if it is a finished run of this system and seed, else ``None``."""
    info = _trace_info(trace)
    if (info.get("status") == "complete" and info.get("seed") == seed
            and info.get("system_yaml") == expected_yaml):
        return info
    return None


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_name(path.name + PART)
    tmp.write_text(json.dumps(data, indent=2, default=str) + "\n")
    os.replace(tmp, path)


def _default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover (not Linux)
        return os.cpu_count() or 1


def sweep(path: str | Path, seeds: str | int | Iterable[int],
          grid: Mapping[str, Any] | Sequence[str] | None, out_dir: str | Path,
          workers: int | None = None, scheduler: str | None = None,
          progress: bool = False) -> dict[str, Any]:
    """Run every seed × parameter combination of a system on dask.distributed.

    Parameters
    ----------
    path : str or Path
        The system YAML file.
    seeds : str, int or iterable of int
        ``"A:B"`` (A ≤ seed < B), ``"7"``, ``"1,4,10:12"``, an int or a list of ints.
    grid : mapping or sequence of str, optional
        ``{KEY: [value, ...]}``: values are YAML texts if strings, else plain data (a list value
        is written ``[[1, 2], [3]]``); a single non-list value is a fixed override. A sequence
        of ``"KEY=V1,V2"`` texts (the CLI's ``--set``) is accepted too.
    out_dir : str or Path
        The output directory (created); traces and ``summary.json`` go there.
    workers : int, optional
        Worker processes of the local cluster (one thread each); default: the number of cores.
    scheduler : str, optional
        Address of an existing dask scheduler (``tcp://host:8786``); then ``workers`` is unused.
    progress : bool
        Show a tqdm bar over the runs (on a terminal only).

    Returns
    -------
    dict
        The summary, as written to ``out_dir/summary.json``; ``submitted`` is the number of runs
        computed by this call (the others were finished already).

    Raises
    ------
    ConfigError
        For bad seeds, grid, output directory or system (before any run starts).
    """
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ConfigError(INSTALL_HINT) from None
    from . import __version__
    from .spec import yamlio
    from .spec.load import dump

    seed_list = parse_seeds(seeds)
    texts = _grid_texts(grid)
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers must be at least 1, got {workers}")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"output is not a directory: {out}")
    runs = plan(seed_list, texts)
    specs = _validate(str(path), runs, seed_list[0])
    spec0 = specs[0]

    def expected_yaml(r: dict) -> str:  # the system_yaml attr a direct run writes
        spec = specs[r["combo"]].model_copy(update={"seed": r["seed"]})
        return dump(spec)

    parsed = {(k, v): yamlio.parse_scalar(v, Location(f"<command line> --set {k}={v}"))
              for k, vs in texts.items() for v in vs}
    out.mkdir(parents=True, exist_ok=True)
    previous: dict[str, dict] = {}
    try:
        old = json.loads((out / SUMMARY).read_text())
        previous = {r["name"]: r for r in old.get("runs", []) if isinstance(r, dict)}
    except (OSError, ValueError, AttributeError, TypeError):
        pass

    records: list[dict[str, Any]] = []
    todo: list[int] = []
    for i, r in enumerate(runs):
        rec = {"name": r["name"], "seed": r["seed"],
               "overrides": {k: parsed[k, v] for k, v in r["values"].items()},
               "trace": r["name"] + ".h5", "status": "pending", "error": None,
               "wall_time": None, "ticks_run": None, "episodes": None,
               "started": None, "finished": None, "reused": False}
        info = None
        if (out / rec["trace"]).is_file():
            info = _finished(out / rec["trace"], r["seed"], expected_yaml(r))
        if info is not None:
            prev = previous.get(r["name"], {})
            rec.update(status="complete", ticks_run=info["ticks_run"],
                       episodes=info["episodes"], wall_time=prev.get("wall_time"),
                       started=prev.get("started"), finished=prev.get("finished"), reused=True)
        else:
            todo.append(i)
        records.append(rec)

    started, t0 = _now(), time.perf_counter()
    summary: dict[str, Any] = {
        "neurosim_version": __version__,
        "system": {"file": str(Path(path).resolve()), "name": spec0.name},
        "seeds": seed_list,
        "grid": {k: [parsed[k, v] for v in vs] for k, vs in texts.items()},
        "swept": [k for k, vs in texts.items() if len(vs) > 1],
        "scheduler": scheduler,
        "workers": None if scheduler else (workers or _default_workers()),
        "runs_total": len(runs), "submitted": len(todo), "reused": len(runs) - len(todo),
        "complete": 0, "failed": 0, "pending": 0,
        "started": started, "finished": None, "wall_time": None,
        "runs": records,
    }

    def save(final: bool = False) -> None:
        counts = Counter(r["status"] for r in records)
        summary.update(complete=counts["complete"], failed=counts["failed"],
                       pending=counts["pending"])
        if final:
            summary.update(finished=_now(), wall_time=round(time.perf_counter() - t0, 3))
        _write_json(out / SUMMARY, summary)

    save()
    if todo:
        _execute(str(Path(path).resolve()), runs, records, todo, out, summary, save,
                 scheduler, progress)
    save(final=True)
    return summary


def _execute(path: str, runs: list[dict], records: list[dict], todo: list[int], out: Path,
             summary: dict, save: Any, scheduler: str | None, progress: bool) -> None:
    """Submit the runs ``todo`` to the cluster and fill in their records as they complete."""
    from distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    dask_log = logging.getLogger("distributed")  # the CLI logs INFO: keep dask's quiet
    level = dask_log.level
    dask_log.setLevel(logging.WARNING)
    cluster = client = None
    futures: dict[Any, int] = {}
    bar = tqdm(total=len(todo), unit="run", desc=summary["system"]["name"], dynamic_ncols=True,
               disable=None if progress else True)
    try:
        if scheduler is None:
            cluster = LocalCluster(n_workers=summary["workers"], threads_per_worker=1,
                                   processes=True, dashboard_address=None)
        try:
            client = Client(scheduler if scheduler is not None else cluster, timeout=15)
        except OSError as exc:
            raise ConfigError(f"cannot connect to the dask scheduler {scheduler}: {exc}") from None
        for i in todo:
            r = runs[i]
            fut = client.submit(run_one, path, r["seed"], r["overrides"],
                                str((out / records[i]["trace"]).resolve()), pure=False,
                                key=f"neurosim-sweep-{r['name']}-{os.urandom(4).hex()}")
            futures[fut] = i
        failed = 0
        for fut in as_completed(futures):
            rec = records[futures[fut]]
            try:
                result = fut.result()
            except Exception as exc:  # the worker died (e.g. killed, out of memory)
                result = {"status": "failed", "error": f"worker: {_error_message(exc)}",
                          "finished": _now(), "trace": None}
            rec.update(result)
            save()
            bar.update()
            if result["status"] == "failed":
                failed += 1
                bar.set_postfix(failed=failed)
    finally:
        bar.close()
        pending = [f for f in futures if not f.done()]
        if client is not None:
            if pending:  # interrupted: the unfinished runs stay pending (resumable)
                client.cancel(pending)
            client.close()
        if cluster is not None:
            cluster.close()
        dask_log.setLevel(level)


# ------------------------------------------------------------------------------ the CLI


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
    import sys

    summary = sweep(args.file, args.seeds, parse_grid(args.overrides), args.output,
                    workers=args.workers, scheduler=args.scheduler, progress=not args.quiet)
    for r in summary["runs"]:
        if r["status"] == "failed":
            print(f"run failed: {r['name']}: {r['error']}", file=sys.stderr)
    if not args.quiet:
        print(f"{summary['system']['name']}: {summary['runs_total']} run(s) "
              f"({summary['submitted']} run, {summary['reused']} already finished): "
              f"{summary['complete']} complete, {summary['failed']} failed "
              f"-> {Path(args.output) / SUMMARY}")
    return 1 if summary["failed"] else 0
