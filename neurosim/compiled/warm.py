"""Warm numba's cache in one process before several start (``python -m neurosim.compiled.warm``).

Processes that start together on a cold cache (a sweep's workers, the test suite's) each
compile the same kernels and write numba's cache files at the same time, which can leave the
index of one process beside the machine code of another (numba/numba#4807): every later
process that loads it crashes. :func:`warm_up` runs two ticks of a system here, so every kernel
it uses (the engine's and its plugins') is compiled and cached, or loaded, before the workers
start; they then only read the cache. Warmers in concurrent processes take turns (a file lock).
"""

from __future__ import annotations

import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from .jit import HAVE_NUMBA

if TYPE_CHECKING:
    from ..spec.schema import SystemSpec


@contextmanager
def _turn() -> Iterator[None]:
    """Hold the machine-wide warm-up lock (where the platform has flock)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    with open(Path(tempfile.gettempdir()) / "neurosim-numba-warm.lock", "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def warm_up(spec: SystemSpec) -> None:
    """Compile, or load from the cache, every kernel a compiled run of ``spec`` calls."""
    if not HAVE_NUMBA:
        return
    from ..build import build
    from ..simulator import Simulator

    with _turn():
        Simulator(build(spec, backend="compiled")).run(2)


def main(argv: list[str] | None = None) -> int:
    """Warm the cache with the system files given (``python -m neurosim.compiled.warm``)."""
    from ..spec import load

    for path in sys.argv[1:] if argv is None else argv:
        warm_up(load(path))
    return 0


if __name__ == "__main__":
    sys.exit(main())
