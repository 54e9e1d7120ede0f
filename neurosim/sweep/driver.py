"""The dask driver: independent jobs on a cluster, with progress, resume and per-job errors.

``neurosim sweep`` and the paper reproduction (``tools/reproduce_paper.py``) both run their
jobs through :func:`run_jobs`: a :class:`distributed.LocalCluster` of single-threaded worker
processes (or an existing cluster by its scheduler address, or this process for debugging),
a tqdm bar, jobs already done skipped, the longest known jobs first, and every failure reported
as the failed job's :class:`Outcome` instead of stopping the others.

A worker that dies while it runs a job (killed, out of memory, a crash in compiled code) costs
that attempt only: the scheduler reruns the job on another worker (a local cluster's nanny
restarts the dead one), up to ``distributed.scheduler.allowed-failures`` times (dask's default
3, read by the scheduler: an external one has its own setting). The job then has one outcome,
whose ``attempts`` counts the starts. A job whose workers died more often than that is reported
failed with the count; one that raises is not retried (its error is the same every time).
dask's ``retries=`` is not used: it reruns jobs that raise, never jobs whose worker died.
"""

from __future__ import annotations

import logging
import math
import os
from collections import Counter, deque
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from typing import Any

from ..errors import ConfigError, NeurosimError

__all__ = ["INSTALL_HINT", "ONE_THREAD", "Job", "Outcome", "default_workers", "error_message",
           "require_distributed", "run_jobs"]

INSTALL_HINT = "running jobs on a cluster needs dask.distributed: pip install 'neurosim[sweep]'"


@dataclass(frozen=True)
class Job:
    """One unit of work: ``fn(*args)``, run in a worker.

    Attributes
    ----------
    name : str
        Unique among the jobs of one call (messages, the dask key).
    fn : callable
        A function the workers can unpickle (module level, or defined in the script run).
    args : tuple
        Its (picklable) arguments.
    duration : float, optional
        Expected seconds, e.g. measured on an earlier run: the longest are submitted first.
    """

    name: str
    fn: Callable[..., Any]
    args: tuple[Any, ...] = ()
    duration: float | None = None


@dataclass(frozen=True)
class Outcome:
    """What one job gave: its return value, or why it failed.

    Attributes
    ----------
    job : Job
        The job.
    value : Any
        ``fn(*args)``; None when it failed.
    error : str or None
        The exception message when the job raised or its workers died; None on success.
    attempts : int
        How many times the job was started: 1, plus one for each worker that died while it
        ran the job (the scheduler then started it again elsewhere).
    """

    job: Job
    value: Any = None
    error: str | None = None
    attempts: int = 1

    @property
    def ok(self) -> bool:
        """Whether the job returned."""
        return self.error is None


def error_message(exc: BaseException) -> str:
    """Return a neurosim error's own message, or ``Type: message`` for any other exception."""
    return str(exc) if isinstance(exc, NeurosimError) else f"{type(exc).__name__}: {exc}"


def default_workers() -> int:
    """Return the number of cores this process may use (the default number of workers)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover (not Linux)
        return os.cpu_count() or 1


def require_distributed() -> None:
    """Raise a ConfigError with the install hint when dask.distributed is missing."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ConfigError(INSTALL_HINT) from None


def _longest_first(jobs: list[Job]) -> list[Job]:
    # Jobs of unknown duration go first, in the given order: any of them may be the longest.
    return sorted(jobs, key=lambda j: -math.inf if j.duration is None else -j.duration)


def run_jobs(
    jobs: Sequence[Job],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    done: Callable[[Job], bool] | None = None,
    on_result: Callable[[Outcome], None] | None = None,
    progress: bool = False,
    desc: str = "jobs",
    unit: str = "job",
) -> list[Outcome]:
    """Run the jobs on a dask cluster; return their outcomes in the order they finished.

    Parameters
    ----------
    jobs : sequence of Job
        The jobs; their names must be unique.
    workers : int, optional
        Worker processes of a local cluster, one thread each (default:
        :func:`default_workers`); 0 runs the jobs here, one after the other (debugging,
        tests). Unused with ``scheduler``.
    scheduler : str, optional
        Address of an existing dask scheduler (``tcp://host:8786``).
    done : callable, optional
        ``done(job)``: True for a job finished on an earlier call, which is then not run and
        has no outcome (resuming).
    on_result : callable, optional
        Called here with each outcome as it arrives (e.g. to save progress).
    progress : bool
        Show a tqdm bar over the jobs to run (on a terminal only).
    desc, unit : str
        The bar's label and unit.

    Returns
    -------
    list of Outcome
        One per job run. A job that raised, or whose worker died, has ``error`` set; the
        others still run.

    Raises
    ------
    ConfigError
        When dask.distributed is missing, ``workers`` is negative or the scheduler cannot be
        reached (before any job starts).
    ValueError
        When two jobs have the same name.
    """
    twice = [n for n, k in Counter(j.name for j in jobs).items() if k > 1]
    if twice:
        raise ValueError(f"job names must be unique: {', '.join(twice)}")
    if workers is not None and workers < 0:
        raise ConfigError(f"the number of workers must be >= 0, got {workers}")
    todo = _longest_first([j for j in jobs if done is None or not done(j)])
    outcomes: list[Outcome] = []
    if not todo:
        return outcomes
    from tqdm import tqdm

    bar = tqdm(total=len(todo), unit=unit, desc=desc, dynamic_ncols=True,
               disable=None if progress else True)
    failed = 0

    def finish(outcome: Outcome) -> None:
        nonlocal failed
        outcomes.append(outcome)
        if on_result is not None:
            on_result(outcome)
        bar.update()
        if not outcome.ok:
            failed += 1
            bar.set_postfix(failed=failed)

    try:
        if workers == 0 and scheduler is None:
            for job in todo:
                try:
                    value = job.fn(*job.args)
                except Exception as exc:  # reported, the others go on
                    finish(Outcome(job, error=error_message(exc)))
                else:
                    finish(Outcome(job, value))
        else:
            _on_cluster(todo, workers or default_workers(), scheduler, finish)
    finally:
        bar.close()
    return outcomes


#: Thread counts of the worker processes: one thread each (the jobs are the parallelism), so
#: numpy's BLAS, OpenMP and numba's threading layer do not oversubscribe the cores. Set before a
#: worker process is spawned (the BLAS libraries read them when numpy is imported).
ONE_THREAD = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
              "NUMBA_NUM_THREADS": "1"}


@contextmanager
def _one_thread_per_worker() -> Iterator[None]:
    """Spawn local workers with :data:`ONE_THREAD`; leave this process's environment as it was.

    A spawned worker inherits this process's environment, so the variables are set here while
    the cluster lives (its nanny also copies them into the workers it restarts), then put back.
    """
    before = {k: os.environ.get(k) for k in ONE_THREAD}
    os.environ.update(ONE_THREAD)
    try:
        yield
    finally:
        for k, v in before.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _killed_message(exc: Any) -> str:
    """Return the error of a job whose every attempt ended with its worker dying."""
    n = exc.allowed_failures + 1
    return (f"its worker died {'once' if n == 1 else f'{n} times'} while running it (killed, "
            "out of memory, or a crash in compiled code); not retried further; the last one was "
            f"{exc.last_worker.address}")


def _lost(address: str, why: object) -> NeurosimError:
    """Return the error of a driver that lost its scheduler (killed, network down)."""
    return NeurosimError(f"lost the dask scheduler {address} ({why}); the jobs not finished "
                         "were not done: run the same command again to resume")


def _on_cluster(todo: list[Job], workers: int, scheduler: str | None,
                finish: Callable[[Outcome], None]) -> None:
    """Run ``todo`` on a local cluster of ``workers`` (or ``scheduler``); finish each.

    The jobs are handed out in their order, one per worker thread: a job is submitted only
    when a thread is free for it. dask given every job at once assigns them to workers up
    front, runs each worker's share in no particular order (the longest job could start last)
    and balances by stealing only after a worker has gone idle; handing them out as threads
    free up keeps every worker busy to the end, longest first, for one scheduler round trip
    (milliseconds) per job. A freed thread gets its next job once the finished job's result
    has been read (one more round trip): the result is held on that worker until then, and a
    next job that killed the worker lost it, so the finished job ran again. The number of
    threads is read again after each job, so workers that join an existing cluster get jobs.

    A job's attempts are read from the scheduler (its count of workers that died running the
    task) while its future is held, one round trip per job. When the scheduler is lost (the
    client gives up reconnecting after dask's ``distributed.comm.timeouts.connect``, cancelling
    the futures), this raises a NeurosimError saying so instead of a connection error.
    """
    require_distributed()
    from distributed import Client, KilledWorker, LocalCluster, as_completed

    dask_log = logging.getLogger("distributed")  # the CLI logs INFO: keep dask's quiet
    level = dask_log.level
    dask_log.setLevel(logging.WARNING)
    cluster = client = None
    futures: dict[Any, Job] = {}
    queue = deque(todo)
    with _one_thread_per_worker():
        try:
            address = scheduler
            if address is None:
                # no dashboard; the scheduler's HTTP endpoints on a free port (its default,
                # 8787, may be another cluster's: dask then warns on stderr)
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                       processes=True, dashboard_address=None,
                                       scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
                address = cluster.scheduler_address
            try:
                client = Client(address, timeout=15)
            except OSError as exc:
                raise ConfigError(f"cannot connect to the dask scheduler {scheduler}: "
                                  f"{exc}") from None
            running = as_completed(loop=client.loop)

            def ask(call: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
                # a call to the scheduler: an OSError here is the connection lost for good
                try:
                    return call(*args, **kwargs)
                except OSError as exc:
                    raise _lost(address, exc) from None

            def deaths(dask_scheduler: Any, key: str) -> int:
                # runs on the scheduler: a local function is pickled by value, so an external
                # scheduler need not have neurosim installed
                task = dask_scheduler.tasks.get(key)
                return 0 if task is None else int(task.suspicious)

            def attempts(fut: Any) -> int:
                return 1 + int(ask(client.run_on_scheduler, deaths, key=fut.key))

            def hand_out() -> None:
                # at least one job in flight: it waits for a worker to join an empty cluster
                threads = max(1, sum(ask(client.nthreads).values()))
                while queue and len(futures) < threads:
                    job = queue.popleft()
                    fut = client.submit(job.fn, *job.args, pure=False,
                                        key=f"{job.name}-{os.urandom(4).hex()}")
                    futures[fut] = job
                    running.add(fut)

            hand_out()
            for fut in running:
                if fut.cancelled():  # by the client itself, when it lost the scheduler
                    raise _lost(address, f"the client cancelled {fut.key}")
                job = futures.pop(fut)
                try:
                    value = fut.result()
                except KilledWorker as exc:  # its workers died more often than allowed
                    outcome = Outcome(job, error=_killed_message(exc),
                                      attempts=exc.allowed_failures + 1)
                except Exception as exc:  # the job raised
                    outcome = Outcome(job, error=error_message(exc), attempts=attempts(fut))
                else:
                    outcome = Outcome(job, value, attempts=attempts(fut))
                fut.release()
                hand_out()  # only now: see the docstring
                finish(outcome)
        finally:
            if client is not None:
                if futures and client.status == "running":  # interrupted: not done (resumable)
                    client.cancel(list(futures))
                client.close()
            if cluster is not None:
                if not futures:
                    # a worker whose last job killed it may still be restarting, and
                    # distributed cannot close a nanny whose process has not started yet
                    with suppress(TimeoutError):
                        cluster.wait_for_workers(workers, timeout=30)
                cluster.close()
            dask_log.setLevel(level)
