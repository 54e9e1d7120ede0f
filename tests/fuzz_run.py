"""Running fuzz cases through the CLI, and what counts as a correct outcome (tests/test_fuzz.py).

A case is a ``neurosim`` command line on files written in a directory of their own. It runs in a
:class:`Worker` process with a time limit; :func:`problem` says what is wrong with the outcome,
if anything: every outcome must be exit 0, or exit 2 with a message that says where (``FILE:LINE:
COL``, the file and the key, or the ``--set`` option), never a traceback, a crash or a hang. A
run (``neurosim run``) may also fail with exit 1, as :class:`neurosim.errors.SimulationError`
does, but not with the catch-all message of an exception the code did not expect; so may a
build that runs out of memory within the build's estimate, naming what it was building.
"""

from __future__ import annotations

import json
import os
import re
import select
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import psutil

WORKER = Path(__file__).with_name("fuzz_worker.py")
#: address space a case may add to the worker's (a careless build fails with MemoryError)
MEMORY_LIMIT = 3 << 30
#: what the build's estimate may reach (it refuses more, exit 2, before allocating)
ESTIMATE_LIMIT = "1G"
#: CPU seconds a case may use; more is a hang. Counted in CPU time, not wall time, so that a
#: machine busy with other work does not turn slow cases into hangs
CPU_LIMIT = float(os.environ.get("NEUROSIM_FUZZ_TIMEOUT", "20"))
#: wall seconds a case may take in any case (a case waiting on nothing is a hang too)
WALL_LIMIT = 10 * CPU_LIMIT


@dataclass
class Outcome:
    """What one case did: its exit code (None: it hung or the process died) and output."""

    argv: list[str]
    rc: int | None
    stdout: str = ""
    stderr: str = ""
    hung: bool = False

    def show(self) -> str:
        """The outcome as a failure message: command, exit code and the end of its output."""
        what = "hung" if self.hung else ("died" if self.rc is None else f"exit {self.rc}")
        return (f"neurosim {' '.join(self.argv)}: {what}\n--- stderr\n{self.stderr[-3000:]}"
                f"\n--- stdout\n{self.stdout[-1000:]}")


class Worker:
    """A ``tests/fuzz_worker.py`` process; restarted after a case that hangs or kills it."""

    def __init__(self) -> None:
        self.proc: subprocess.Popen[str] | None = None
        self.cases = 0

    def _start(self) -> subprocess.Popen[str]:
        env = dict(os.environ, PYTHONHASHSEED="0", NEUROSIM_MEMORY_LIMIT=ESTIMATE_LIMIT)
        self.proc = subprocess.Popen(
            [sys.executable, str(WORKER), str(MEMORY_LIMIT)], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env)
        return self.proc

    def ask(self, argv: list[str], cwd: Path) -> Outcome:
        """Run ``neurosim ARGV`` in ``cwd`` within :data:`CPU_LIMIT` and :data:`WALL_LIMIT`."""
        self.cases += 1
        proc = self.proc if self.proc is not None and self.proc.poll() is None else self._start()
        assert proc.stdin is not None and proc.stdout is not None
        proc.stdin.write(json.dumps({"argv": argv, "cwd": str(cwd)}) + "\n")
        proc.stdin.flush()
        ps = psutil.Process(proc.pid)
        cpu0, t0 = _cpu(ps), time.monotonic()
        ready: list = []
        while not ready and _cpu(ps) - cpu0 < CPU_LIMIT and time.monotonic() - t0 < WALL_LIMIT:
            ready, _, _ = select.select([proc.stdout], [], [], 0.5)
        line = proc.stdout.readline() if ready else ""
        if not line:  # a hang (nothing within the limits) or a dead process (EOF)
            hung = proc.poll() is None
            used = _cpu(ps) - cpu0 if hung else 0.0
            self.close()
            return Outcome(argv, None, hung=hung, stderr=(
                f"(no answer after {used:.0f} s of CPU, {time.monotonic() - t0:.0f} s)" if hung
                else f"(the process died: {proc.returncode})"))
        reply = json.loads(line)
        return Outcome(argv, reply["rc"], reply["stdout"], reply["stderr"])

    def close(self) -> None:
        """Stop the worker process (if it runs)."""
        if self.proc is None:
            return
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        for stream in (self.proc.stdin, self.proc.stdout):
            if stream is not None:
                stream.close()
        self.proc = None


def _cpu(ps: psutil.Process) -> float:
    """CPU seconds the process has used (0 once it is gone)."""
    try:
        t = ps.cpu_times()
    except psutil.NoSuchProcess:
        return 0.0
    return t.user + t.system


_LOCATED = re.compile(r"^(?P<file>.+?):(?P<line>\d+):(?P<col>\d+): error: ", re.M)
_KEYED = re.compile(r"^(?P<file>.+?): error: (?P<key>[^\s:]+): ", re.M)


def problem(out: Outcome, files: list[Path], cwd: Path, run: bool = False) -> str | None:
    """Return what is wrong with an outcome (None: nothing).

    Parameters
    ----------
    out : Outcome
        The case's outcome.
    files : list of Path
        The case's input files: an exit-2 message must name one of them.
    cwd : Path
        The directory the case ran in (relative names are relative to it).
    run : bool
        The case was ``neurosim run``: exit 1 of a failing run is allowed.
    """
    if out.rc is None:
        return "hang" if out.hung else "crash: the process died"
    if "Traceback (most recent call last)" in out.stderr:
        return "traceback"
    if "rerun with --debug" in out.stderr:
        return "an unexpected exception"
    if out.rc == 0:
        return None
    if out.rc == 1 and run and out.stderr.startswith("run failed: "):
        return None
    if out.rc == 1 and out.stderr.startswith("error: out of memory building "):
        return None  # within the estimate's limit, the part that did not fit is named
    if out.rc != 2:
        return f"exit {out.rc}"
    named = {str(f) for f in files} | {str(f.relative_to(cwd)) for f in files}
    named |= {str(f.resolve()) for f in files}
    for rx in (_LOCATED, _KEYED):
        if any(m["file"] in named for m in rx.finditer(out.stderr)):
            return None
    if re.search(r"^<command line> --set .*: error: ", out.stderr, re.M | re.S):
        return None  # a bad override: the option itself is the place
    return "exit 2 without the file and line (or key) of the problem"


def check(worker: Worker, argv: list[str], files: list[Path], cwd: Path,
          run: bool = False) -> Outcome:
    """Run one case and fail (AssertionError) if its outcome is wrong."""
    t = time.perf_counter()
    out = worker.ask(argv, cwd)
    what = problem(out, files, cwd, run)
    assert what is None, f"{what} ({time.perf_counter() - t:.1f} s)\n{out.show()}"
    return out
