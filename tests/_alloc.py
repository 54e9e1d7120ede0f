"""One way to measure what a piece of code allocates on the Python heap (tracemalloc)."""

from __future__ import annotations

import tracemalloc
from collections.abc import Callable


def peak_allocated(run: Callable[[], object]) -> int:
    """Peak bytes allocated while ``run()`` executes, above what was live when it started.

    Numpy buffers are traced too, so a step that allocates one temporary array of n float64
    shows as at least 8 n bytes.
    """
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        run()
        return tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()
