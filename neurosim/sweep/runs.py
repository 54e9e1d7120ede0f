"""Running a sweep: one run per worker (:func:`run_one`) and the whole sweep (:func:`sweep`).

:func:`sweep` validates every combination, decides which runs are finished already (resume),
writes ``summary.json`` as runs complete and hands the rest to :func:`.driver.run_jobs`.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import re
import time
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..errors import ConfigError, Location
from ..jsonio import PART, write_json
from .driver import Job, Outcome, default_workers, error_message, require_distributed, run_jobs
from .plan import grid_texts, parse_seeds, plan

__all__ = ["SUMMARY", "run_one", "sweep"]

SUMMARY = "summary.json"

#: an attempt's file (``NAME.h5.<8 hex>.part``, or ``NAME.h5.part`` as written before attempts
#: had files of their own); group 1 is the trace it becomes
_ATTEMPT = re.compile(r"(.+\.h5)(?:\.[0-9a-f]{8})?" + re.escape(PART))


def _now() -> str:
    # UTC, to the millisecond, as the summary's timestamps
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="milliseconds")


def _trace_info(path: Path) -> dict[str, Any]:
    """Status, ticks and episode outcomes from a trace's root attributes and ``/episodes``."""
    from ..trace import Trace

    try:
        with Trace(path) as tr:
            attrs, episodes = tr.attrs, tr.episodes
    except Exception:  # an unreadable file is simply not finished
        return {}
    outcomes = Counter(e["outcome"] for e in episodes)
    return {"status": attrs.get("status"), "seed": attrs.get("seed"),
            "system_yaml": attrs.get("system_yaml"), "ticks_run": attrs.get("ticks_run"),
            "episodes": {"count": len(episodes), "outcomes": dict(sorted(outcomes.items()))}}


def _attempt_file(final: Path) -> Path:
    """Return a file of its own for one attempt at a run: ``NAME.h5.<8 hex>.part``.

    Two attempts at one run can be writing at once: a worker the scheduler gave up on (lost
    heartbeats) that still runs, or a killed sweep's job still running on an external cluster
    while the restarted sweep runs it again. Each writes its own file and renames it to the
    trace when it ends, so neither truncates, renames or reads the other's half-written file;
    the last to end leaves its trace (the same data: same system, same seed).
    """
    return final.with_name(f"{final.name}.{os.urandom(4).hex()}{PART}")


def _remove_leftovers(out: Path, traces: Iterable[str]) -> None:
    """Remove the attempt files of these traces in ``out``: attempts that never ended.

    Their writers are dead (a killed worker or sweep), or write results nobody waits for (a
    killed sweep's job on an external cluster: it then finds its file gone and ends failed).
    """
    wanted = set(traces)
    for entry in os.scandir(out):
        m = _ATTEMPT.fullmatch(entry.name)
        if m is not None and m.group(1) in wanted:
            Path(entry.path).unlink(missing_ok=True)


def run_one(path: str, seed: int, overrides: list[str], out: str) -> dict[str, Any]:
    """Run one sweep point (in a worker) and return its summary record.

    Loads the system (which imports its plugins in the worker), runs it into a file of this
    attempt's own (:func:`_attempt_file`) and renames that to ``out`` when the run ends,
    complete or failed: ``out`` is never a half-written trace, and an earlier trace there is
    replaced in one step. Never raises for a failing run: the error is in the record (a
    ``SystemExit`` too, which would otherwise end the worker and be retried on the next).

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
    from ..runner import run
    from ..spec.load import load

    final = Path(out)
    part = _attempt_file(final)
    started, t0 = _now(), time.perf_counter()
    status, error = "complete", None
    try:
        run(load(path, overrides, seed=seed), part)
    except (Exception, SystemExit) as exc:  # e.g. a plugin calling sys.exit()
        status, error = "failed", error_message(exc)
    wall = time.perf_counter() - t0
    made = part.exists()
    info = _trace_info(part) if made else {}
    if made:
        os.replace(part, final)
    # without a trace of its own the attempt leaves NAME.h5 alone: it may be another attempt's
    # (this one's file removed by a restarted sweep), and an earlier sweep's is not listed
    if status == "complete" and info.get("status") != "complete":
        status, error = "failed", f"trace not complete (status {info.get('status')!r})"
    return {"status": status, "error": error, "wall_time": round(wall, 4),
            "ticks_run": info.get("ticks_run"),
            "episodes": info.get("episodes", {"count": 0, "outcomes": {}}),
            "started": started, "finished": _now(),
            "trace": final.name if made else None}


def _validate(path: str, runs: list[dict], seed: int) -> dict[int, Any]:
    """Load and build every parameter combination once (with ``seed``); return the specs."""
    from ..build import build
    from ..spec.load import load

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
        computed by this call (the others were finished already), ``retried`` the number of
        them started again because a worker died running them (a run's ``attempts``).

    Raises
    ------
    ConfigError
        For bad seeds, grid, output directory or system (before any run starts).
    """
    require_distributed()
    from .. import __version__
    from ..compiled.warm import warm_up
    from ..spec import yamlio
    from ..spec.load import dump

    seed_list = parse_seeds(seeds)
    texts = grid_texts(grid)
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers must be at least 1, got {workers}")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"output is not a directory: {out}")
    runs = plan(seed_list, texts)
    specs = _validate(str(path), runs, seed_list[0])
    spec0 = specs[0]
    warm_up(spec0)  # the workers then load the compiled kernels instead of all compiling them

    def expected_yaml(r: dict) -> str:  # the system_yaml attr a direct run writes
        spec = specs[r["combo"]].model_copy(update={"seed": r["seed"]})
        return dump(spec)

    parsed = {(k, v): yamlio.parse_scalar(v, Location(f"<command line> --set {k}={v}"))
              for k, vs in texts.items() for v in vs}
    out.mkdir(parents=True, exist_ok=True)
    traces = [r["name"] + ".h5" for r in runs]
    _remove_leftovers(out, traces)  # of a killed sweep's attempts
    previous: dict[str, dict] = {}
    try:
        old = json.loads((out / SUMMARY).read_text())
        previous = {r["name"]: r for r in old.get("runs", []) if isinstance(r, dict)}
    except (OSError, ValueError, AttributeError, TypeError):
        pass

    records: list[dict[str, Any]] = []
    todo: list[int] = []  # the runs not finished already
    for i, r in enumerate(runs):
        rec = {"name": r["name"], "seed": r["seed"],
               "overrides": {k: parsed[k, v] for k, v in r["values"].items()},
               "trace": traces[i], "status": "pending", "error": None,
               "wall_time": None, "ticks_run": None, "episodes": None,
               "started": None, "finished": None, "attempts": None, "reused": False}
        # finished: the last summary lists the run complete (its row is written, atomically,
        # after the trace was renamed into place) and the trace is closed complete, from the
        # same system and seed. A trace renamed just before the sweep was killed, without its
        # row, is run again; so is any trace not closed complete.
        prev = previous.get(r["name"], {})
        info = None
        if prev.get("status") == "complete" and (out / rec["trace"]).is_file():
            info = _finished(out / rec["trace"], r["seed"], expected_yaml(r))
        if info is not None:
            rec.update(status="complete", ticks_run=info["ticks_run"],
                       episodes=info["episodes"], wall_time=prev.get("wall_time"),
                       started=prev.get("started"), finished=prev.get("finished"),
                       attempts=prev.get("attempts"), reused=True)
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
        "workers": None if scheduler else (workers or default_workers()),
        "runs_total": len(runs), "submitted": len(todo), "reused": len(runs) - len(todo),
        "complete": 0, "failed": 0, "pending": 0, "retried": 0,
        "started": started, "finished": None, "wall_time": None,
        "runs": records,
    }

    def save(final: bool = False) -> None:
        counts = Counter(r["status"] for r in records)
        summary.update(complete=counts["complete"], failed=counts["failed"],
                       pending=counts["pending"],
                       retried=sum((r["attempts"] or 1) > 1 for r in records))
        if final:
            summary.update(finished=_now(), wall_time=round(time.perf_counter() - t0, 3))
        write_json(out / SUMMARY, summary, indent=2)

    save()
    by_name = {r["name"]: i for i, r in enumerate(runs)}
    resolved = str(Path(path).resolve())
    jobs = [Job(r["name"], run_one, (resolved, r["seed"], r["overrides"],
                                     str((out / records[i]["trace"]).resolve())))
            for i, r in enumerate(runs)]

    def record(outcome: Outcome) -> None:
        rec = records[by_name[outcome.job.name]]
        if outcome.ok:
            rec.update(outcome.value, attempts=outcome.attempts)
        else:  # run_one reports a failing run itself: here its workers died, or run_one raised
            rec.update(status="failed", error=outcome.error, finished=_now(), trace=None,
                       attempts=outcome.attempts)
        save()

    run_jobs(jobs, workers=summary["workers"], scheduler=scheduler,
             done=lambda job: records[by_name[job.name]]["reused"], on_result=record,
             progress=progress, desc=spec0.name, unit="run")
    _remove_leftovers(out, traces)  # of attempts whose worker died
    save(final=True)
    return summary
