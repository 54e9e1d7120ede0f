"""Sweeps survive faults: killed workers, a killed sweep, runs that fail, an external cluster.

Each fault is made for real: SIGKILL of a dask worker while it runs a run (its process found as
the one holding the run's file open, or by ``client.run(os.getpid)``), SIGKILL of the
``neurosim sweep`` process, and a ``dask scheduler`` + ``dask worker`` pair started here on
127.0.0.1. Every wait has a deadline, and every process started here is ended in a fixture or a
``finally``, by its id.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import dask
import h5py
import pytest

from neurosim.errors import NeurosimError
from neurosim.modules import Module, Port
from neurosim.sweep import Job, run_jobs, run_one, sweep
from neurosim.types.base import Params
from neurosim.types.registry import MODULES

distributed = pytest.importorskip("distributed")
psutil = pytest.importorskip("psutil")  # a dependency of distributed

NEUROSIM = str(Path(sys.executable).with_name("neurosim"))
DASK = str(Path(sys.executable).with_name("dask"))
#: a run of the delay line long enough (a quarter of a second, more on a busy machine) to be
#: killed in its middle
LONG = "ticks=200000"
WAIT = 120.0  # seconds: the deadline of every wait (a loaded machine is slow, never stuck)


@pytest.fixture
def system(root):
    return root / "systems" / "examples" / "delay_line.yaml"


def wait_for(what, condition, timeout=WAIT, every=0.02):
    """Poll ``condition()`` until it returns something true; return that, or fail the test."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(every)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def attempts_in_progress(out):
    """The attempt files (``NAME.h5.<hex>.part``) in ``out``: runs being written."""
    return sorted(out.glob("*.h5.*.part")) if out.is_dir() else []


def holder(parent, files):
    """The process under ``parent`` holding one of ``files`` open: the worker running it."""
    wanted = {str(f) for f in files}
    for proc in parent.children(recursive=True):
        try:
            if any(f.path in wanted for f in proc.open_files()):
                return proc
        except psutil.Error:  # ended meanwhile
            continue
    return None


def summary_of(out):
    try:
        return json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        return None


def status_of(trace):
    with h5py.File(trace, "r") as f:
        return f.attrs["status"], int(f.attrs["ticks_run"])


def end_group(proc):
    """SIGKILL the process group of ``proc`` (started here with start_new_session) and reap."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(timeout=WAIT)


def kill_a_worker_in_a_run(proc, out):
    """SIGKILL the worker (under the sweep ``proc``) that is writing a run; return the run."""
    sweeper = psutil.Process(proc.pid)
    worker = wait_for("a worker writing a run", lambda: holder(sweeper, attempts_in_progress(out)))
    victim = next(Path(f.path) for f in worker.open_files() if f.path.endswith(".part"))
    worker.send_signal(signal.SIGKILL)
    return victim.name.split(".h5.")[0]


def sweep_command(system, out, *extra):
    return [NEUROSIM, "sweep", str(system), "--seeds", "0:3", "--set", LONG, "--workers", "2",
            "-o", str(out), *extra]


def test_worker_killed_in_a_run_is_retried_and_the_summary_shows_it_once(system, tmp_path):
    # the scheduler starts the run again on the other worker; the nanny restarts the dead one
    out = tmp_path / "out"
    proc = subprocess.Popen(sweep_command(system, out), start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        name = kill_a_worker_in_a_run(proc, out)
        stdout, stderr = proc.communicate(timeout=WAIT)
    finally:
        end_group(proc)
    assert proc.returncode == 0, stderr
    assert "3 complete, 0 failed, 1 retried after a worker died" in stdout
    summary = summary_of(out)
    assert [r["name"] for r in summary["runs"]] == ["seed0000", "seed0001", "seed0002"]
    assert (summary["complete"], summary["failed"], summary["retried"]) == (3, 0, 1)
    attempts = {r["name"]: r["attempts"] for r in summary["runs"]}
    assert attempts == {n: 2 if n == name else 1 for n in attempts}
    for r in summary["runs"]:
        assert status_of(out / r["trace"]) == ("complete", 200000)
    assert not list(out.glob("*.part"))  # the killed attempt's file is gone


@pytest.mark.slow
def test_worker_deaths_beyond_the_limit_fail_the_run_and_the_others_finish(system, tmp_path):
    # no retry allowed (the scheduler's allowed-failures 0): one death fails the run, exit 1
    out = tmp_path / "out"
    env = dict(os.environ, DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="0")
    proc = subprocess.Popen(sweep_command(system, out), start_new_session=True, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        name = kill_a_worker_in_a_run(proc, out)
        stdout, stderr = proc.communicate(timeout=WAIT)
    finally:
        end_group(proc)
    assert proc.returncode == 1
    assert f"run failed: {name}: its worker died once while running it" in stderr
    assert "2 complete, 1 failed" in stdout
    summary = summary_of(out)
    failed = [r for r in summary["runs"] if r["status"] == "failed"]
    assert [r["name"] for r in failed] == [name] and failed[0]["trace"] is None
    assert not list(out.glob("*.part"))


def test_killed_sweep_resumes_without_redoing_finished_runs(system, tmp_path):
    out = tmp_path / "out"
    command = sweep_command(system, out)
    command[command.index("0:3")] = "0:4"
    proc = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        def midway():  # two runs finished (their rows written) and another one being written
            summary = summary_of(out)
            if summary is None or summary["complete"] < 2:
                return None
            done = {r["name"] for r in summary["runs"] if r["status"] == "complete"}
            return [p for p in attempts_in_progress(out) if p.name.split(".h5.")[0] not in done]

        wait_for("two runs finished and one running", midway)
        os.kill(proc.pid, signal.SIGKILL)  # the sweep alone: its workers go with it
        proc.wait(timeout=WAIT)
        wait_for("the killed sweep's workers to exit", lambda: not any(
            _in_group(p, proc.pid) for p in psutil.process_iter()), timeout=30)
    finally:
        end_group(proc)
    killed = summary_of(out)
    done = [r for r in killed["runs"] if r["status"] == "complete"]
    half = attempts_in_progress(out)
    assert done and half
    kept = {r["name"]: os.stat(out / r["trace"]).st_ino for r in done}
    # the sweep killed after a trace was renamed into place but before its row was written:
    # that trace is not finished, whatever it holds
    unlisted = done[-1]
    del kept[unlisted["name"]]
    # a half-written trace under a run's final name, listed complete: still not finished
    stale = out / (half[0].name.split(".h5.")[0] + ".h5")
    stale.write_bytes(half[0].read_bytes())
    for r in killed["runs"]:
        if r["name"] == unlisted["name"]:
            r["status"] = "pending"
        if r["trace"] == stale.name:
            r["status"] = "complete"
    (out / "summary.json").write_text(json.dumps(killed))
    stale_inode = os.stat(stale).st_ino

    again = subprocess.run(command, capture_output=True, text=True, timeout=WAIT)
    assert again.returncode == 0, again.stderr
    summary = summary_of(out)
    assert [r["name"] for r in summary["runs"]] == [f"seed{s:04d}" for s in range(4)]
    assert (summary["complete"], summary["failed"]) == (4, 0)
    assert summary["reused"] == len(kept) >= 1 and summary["submitted"] == 4 - len(kept)
    for r in summary["runs"]:
        assert r["reused"] == (r["name"] in kept)
        assert status_of(out / r["trace"]) == ("complete", 200000)
        if r["name"] in kept:  # not redone: the very same file
            assert os.stat(out / r["trace"]).st_ino == kept[r["name"]]
    assert os.stat(stale).st_ino != stale_inode  # replaced by a new, complete trace
    assert not list(out.glob("*.part"))  # the killed sweep's attempt files are removed


def _in_group(proc, pgid):
    try:
        return os.getpgid(proc.pid) == pgid
    except (ProcessLookupError, PermissionError):
        return False


def test_two_attempts_at_one_run_at_once_both_end_complete(system, tmp_path):
    # e.g. a killed sweep's run still going on an external cluster while the restarted sweep
    # runs it again: each attempt writes its own file and renames it into place (two threads
    # here: the same files as two workers, without a cluster)
    out = tmp_path / "seed0000.h5"
    attempts = [in_thread(run_one, str(system), 0, [LONG], str(out)) for _ in range(2)]
    for thread, _ in attempts:
        thread.join(WAIT)
    records = [result.get("value") or result for _, result in attempts]
    assert [r.get("status") for r in records] == ["complete", "complete"], records
    assert [r["error"] for r in records] == [None, None]
    assert status_of(out) == ("complete", 200000)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["seed0000.h5"]


@MODULES.register("test.exits")
class Exits(Module):
    """Copies its input to its output until tick ``at``, where it calls ``sys.exit``."""

    class Params(Params):
        at: int = 3

    def __init__(self, params, ctx):
        super().__init__(params, ctx)
        self.inputs = {"x": Port(1)}
        self.outputs = {"y": Port(1)}

    def step(self, inputs, outputs):
        if self.ctx.tick == self.params.at:
            sys.exit(3)
        outputs["y"][:] = inputs["x"]


EXITS = """
neurosim: 1
name: exits
ticks: 20
processes:
  io:
    module: {type: test.exits, params: {at: 3}, inputs: {x: a}, outputs: {y: b}}
    groups:
      a: {shape: 1, neuron: {type: random_spike, probability: 1.0}}
      b: {shape: 1}
record:
  groups: {b: [act]}
"""


def _run_here(path, seed, overrides, out):
    """A job: one sweep run in a worker that has imported this file (test.exits registered)."""
    return run_one(path, seed, overrides, out)


def test_run_that_exits_or_crashes_its_worker_is_reported_and_the_others_finish(
        write, system, tmp_path):
    exits = write(EXITS, "exits.yaml")
    jobs = [Job("exits", _run_here, (str(exits), 0, [], str(tmp_path / "exits.h5"))),
            Job("ok", _run_here, (str(system), 0, ["ticks=20"], str(tmp_path / "ok.h5"))),
            Job("crash", os._exit, (1,))]  # its worker dies every time
    # one worker: a job's result stays on its worker until the driver reads it, so a crash
    # retried by the scheduler onto a worker whose job had just finished lost that result and
    # ran the job again (attempts 2, now and then); one at a time, the driver reads each result
    # before it hands out the next job
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):  # one retry
        outcomes = {o.job.name: o for o in run_jobs(jobs, workers=1)}
    exited = outcomes["exits"].value  # a run's sys.exit fails the run, not its worker
    assert exited["status"] == "failed" and exited["error"] == "SystemExit: 3"
    assert outcomes["exits"].attempts == 1  # (before, it killed 4 workers: a KilledWorker)
    assert status_of(tmp_path / "exits.h5") == ("failed", 3)
    crash = outcomes["crash"]
    assert not crash.ok and crash.attempts == 2
    assert crash.error.startswith("its worker died 2 times while running it")
    assert outcomes["ok"].value["status"] == "complete" and outcomes["ok"].attempts == 1


@pytest.fixture
def dask_cluster(tmp_path):
    """A ``dask scheduler`` and a ``dask worker`` (two nanny'd processes, one thread each) on
    127.0.0.1, free ports; yields ``address`` and the ``scheduler`` process; both are ended
    even on failure."""
    info = tmp_path / "scheduler.json"
    env = dict(os.environ, OMP_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    common = {"start_new_session": True, "env": env, "cwd": tmp_path,
              "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--dashboard-address", "127.0.0.1:0", "--no-dashboard",
                               "--scheduler-file", str(info)], **common)]
    try:
        address = wait_for("the scheduler's address", lambda: info.is_file() and (
            summary := _json(info)) and summary.get("address"), every=0.1)
        procs.append(subprocess.Popen(
            [DASK, "worker", address, "--nworkers", "2", "--nthreads", "1", "--host",
             "127.0.0.1", "--no-dashboard", "--local-directory", str(tmp_path / "dask")],
            **common))
        with distributed.Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=WAIT)
        yield SimpleNamespace(address=address, scheduler=procs[0])
    finally:
        for proc in procs:
            end_group(proc)


def _json(path):
    try:
        return json.loads(path.read_text())
    except ValueError:  # being written
        return None


def in_progress_on(client, out):
    """A worker whose run has opened its file: ``(worker address, run name)``, else None."""
    for address, keys in client.processing().items():
        for key in keys:
            name = str(key).rsplit("-", 1)[0]
            if list(out.glob(f"{name}.h5.*.part")):
                return address, name
    return None


def in_thread(fn, *args, **kwargs):
    """Start ``fn`` in a daemon thread; return the thread and the dict its result goes to."""
    result = {}

    def target():
        try:
            result["value"] = fn(*args, **kwargs)
        except Exception as exc:  # for the test to look at
            result["error"] = exc

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    return thread, result


def test_external_scheduler_runs_a_sweep_and_survives_a_killed_worker(
        system, tmp_path, dask_cluster):
    out = tmp_path / "out"
    with distributed.Client(dask_cluster.address, timeout=30, set_as_default=False) as client:
        pids = client.run(os.getpid)  # worker address -> pid
        thread, result = in_thread(sweep, system, "0:3", [LONG], out,
                                   scheduler=dask_cluster.address)
        address, name = wait_for("a run in progress on the cluster",
                                 lambda: in_progress_on(client, out))
        os.kill(pids[address], signal.SIGKILL)
        thread.join(WAIT)
    assert not thread.is_alive(), "the sweep did not end"
    summary = result["value"]
    assert summary["scheduler"] == dask_cluster.address and summary["workers"] is None
    assert (summary["complete"], summary["failed"], summary["retried"]) == (3, 0, 1)
    assert {r["name"]: r["attempts"] for r in summary["runs"]} == {
        f"seed{s:04d}": 2 if f"seed{s:04d}" == name else 1 for s in range(3)}
    for r in summary["runs"]:
        assert status_of(out / r["trace"]) == ("complete", 200000)
    assert not list(out.glob("*.part"))


@pytest.mark.slow
def test_lost_scheduler_ends_the_sweep_with_a_message(system, tmp_path, dask_cluster):
    # the client gives up reconnecting after dask's connect timeout; the sweep must say so
    out = tmp_path / "out"
    with distributed.Client(dask_cluster.address, timeout=30, set_as_default=False) as client:
        thread, result = in_thread(sweep, system, "0:3", [LONG], out,
                                   scheduler=dask_cluster.address)
        wait_for("a run in progress on the cluster", lambda: in_progress_on(client, out))
    end_group(dask_cluster.scheduler)
    thread.join(WAIT)
    assert not thread.is_alive(), "the sweep did not end"
    error = result["error"]
    assert isinstance(error, NeurosimError), repr(error)
    assert str(error).startswith(f"lost the dask scheduler {dask_cluster.address}")
    assert "run the same command again to resume" in str(error)
    assert summary_of(out)["pending"] >= 1


@pytest.mark.slow
def test_killed_sweep_restarted_while_its_runs_go_on_in_the_cluster(
        system, tmp_path, dask_cluster):
    # the external cluster goes on with the killed sweep's runs; the rerun runs them too
    out = tmp_path / "out"
    command = [NEUROSIM, "sweep", str(system), "--seeds", "0:3", "--set", LONG,
               "--scheduler", dask_cluster.address, "-o", str(out)]
    proc = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        wait_for("a run in progress", lambda: attempts_in_progress(out))
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=WAIT)
    finally:
        end_group(proc)
    again = subprocess.run(command, capture_output=True, text=True, timeout=WAIT)
    assert again.returncode == 0, again.stderr
    summary = summary_of(out)
    assert (summary["complete"], summary["failed"]) == (3, 0)
    with distributed.Client(dask_cluster.address, timeout=30, set_as_default=False) as client:
        wait_for("the killed sweep's runs to end", lambda: not any(
            client.processing().values()))
        time.sleep(0.5)  # a released task's last lines (its rename) after the worker's report
    for r in summary["runs"]:  # whichever attempt renamed its file last, the trace is whole
        assert status_of(out / r["trace"]) == ("complete", 200000)
    assert not list(out.glob("*.part"))  # the orphans' files were removed by the rerun
