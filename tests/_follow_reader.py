"""A reader process for tests/test_trace_faults.py: follows a trace another process writes.

Usage: python tests/_follow_reader.py PATH SECONDS N

For SECONDS, reads the trace that ``tests/_kill_writer.py stream PATH N ...`` is writing, as
fast as it can, alternately through :class:`neurosim.trace.Trace` and through plain h5py in
SWMR mode, and checks every row it is given against the values the writer wrote at that tick.
Prints ``ok READS ROWS`` (the number of reads, the most rows seen in one) or ``bad: WHAT``
for the first row that was not complete, and exits 0 either way.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from neurosim.trace import Trace  # noqa: E402
from tests._kill_writer import expected_act, expected_pose  # noqa: E402


def check(ticks: np.ndarray, act: np.ndarray, pose: np.ndarray, n: int, how: str) -> str | None:
    """Return what is wrong with the rows read, or ``None``."""
    k = len(ticks)
    if not np.array_equal(ticks, np.arange(k)):
        return f"{how}: /ticks is not 0..{k - 1}: {ticks[-5:]}"
    if len(act) < k or len(pose) < k:
        return f"{how}: {k} ticks but {len(act)} act and {len(pose)} pose rows"
    if not np.array_equal(act[:k], expected_act(np.arange(k)[:, None], n)):
        bad = int(np.flatnonzero((act[:k] != expected_act(np.arange(k)[:, None], n)).any(1))[0])
        return f"{how}: act row {bad} of {k} is {act[bad][:4]}"
    want = np.stack([expected_pose(t) for t in range(k)]) if k else np.zeros((0, 3))
    if not np.array_equal(pose[:k], want):
        return f"{how}: pose rows differ"
    return None


def main(path: str, seconds: str, n: str) -> None:
    width = int(n)
    reads = most = 0
    end = time.monotonic() + float(seconds)
    with Trace(path) as tr, h5py.File(path, "r", swmr=True) as f:
        while time.monotonic() < end:
            # the Trace API: every call re-reads the current length
            ticks = tr.ticks
            k = len(ticks)
            problem = check(ticks, tr.group("a", ticks=slice(0, k)),
                            tr.module("arena", "pose", ticks=slice(0, k)), width, "Trace")
            # plain h5py: /ticks first (its length counts the complete rows), then the series
            ds = f["ticks"]
            ds.refresh()
            ticks = ds[:]
            act, pose = f["groups/a/act"], f["modules/arena/pose"]
            act.refresh()
            pose.refresh()
            problem = problem or check(ticks, act[: len(ticks)], pose[: len(ticks)], width,
                                       "h5py")
            if problem:
                print(f"bad: {problem}", flush=True)
                return
            reads += 2
            most = max(most, k, len(ticks))
    print(f"ok {reads} {most}", flush=True)


if __name__ == "__main__":
    main(*sys.argv[1:])
