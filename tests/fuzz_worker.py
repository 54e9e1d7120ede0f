"""A worker process for tests/test_fuzz.py: runs ``neurosim.cli.main`` on one case at a time.

Usage: python tests/fuzz_worker.py MEMORY_LIMIT_BYTES

Each stdin line is a JSON object ``{"argv": [...], "cwd": DIR}``; the worker runs the CLI's entry
point in-process (imports and numba's kernels are loaded once, so a case costs milliseconds) and
answers with one JSON line ``{"rc": CODE, "stdout": TEXT, "stderr": TEXT}``. The fuzzer kills
and restarts the worker when a case takes too long (a hang) or the process dies (a crash), so
neither can take the test run with it.

The address space is limited to MEMORY_LIMIT_BYTES more than the worker has mapped after its
imports: a mutated size that a careless build would allocate fails here with MemoryError
instead of swapping the machine.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import os
import resource
import sys
import traceback
from pathlib import Path
from typing import Any

if sys.path and Path(sys.path[0]).resolve() == Path(__file__).resolve().parent:
    del sys.path[0]  # tests/synthant/ would shadow the installed synthant package


class _CurrentStderr(io.TextIOBase):
    """Logging's stream: whatever ``sys.stderr`` is at the time of the write.

    ``logging.basicConfig`` in ``main`` keeps the stream it was given; without this, the first
    case's captured stderr would receive every later case's log lines.
    """

    def write(self, s: str) -> int:
        return sys.stderr.write(s)


def _stream(errors: str) -> io.TextIOWrapper:
    # the real process's streams: stdout is strict UTF-8, stderr replaces what it cannot encode
    return io.TextIOWrapper(io.BytesIO(), encoding="utf-8", errors=errors, newline="\n")


def _text(stream: io.TextIOWrapper) -> str:
    stream.flush()
    buf = stream.buffer
    assert isinstance(buf, io.BytesIO)
    return buf.getvalue().decode("utf-8", errors="replace")


def run_case(argv: list[str], cwd: str) -> dict[str, Any]:
    """Run ``neurosim ARGV`` in ``cwd`` as the console script would; return its outcome."""
    from neurosim.cli import main

    out, err = _stream("strict"), _stream("backslashreplace")
    os.chdir(cwd)
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as exc:  # argparse's usage errors
            rc = exc.code if isinstance(exc.code, int) else 2
        except BaseException:  # the CLI let something escape: a crash, shown with its traceback
            traceback.print_exc()
            rc = -1
    return {"rc": rc, "stdout": _text(out), "stderr": _text(err)}


def _mapped_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[0]) * resource.getpagesize()


def main() -> None:
    import neurosim.build  # noqa: F401  (the imports every case needs, before the limit)
    import neurosim.cli  # noqa: F401
    import neurosim.runner  # noqa: F401

    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=_CurrentStderr())
    limit = _mapped_bytes() + int(sys.argv[1])
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    reply = sys.stdout
    sys.stdout = sys.stderr  # nothing but the replies goes down the pipe
    for line in sys.stdin:
        case = json.loads(line)
        reply.write(json.dumps(run_case(case["argv"], case["cwd"])) + "\n")
        reply.flush()


if __name__ == "__main__":
    main()
