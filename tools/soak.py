"""Soak: one long recorded run of the whole ant, its resident memory printed as it goes.

Runs ``systems/synthant.yaml`` (enough episodes that the run never ends early) for ``--ticks``
ticks with recording on, as ``neurosim run`` records it, and prints the process's resident set
size (psutil) every ``--every`` ticks, then the start and end RSS and the growth. The start RSS
is taken after the first stretch, once numba's kernels, HDF5's chunk caches and the recorder's
blocks exist: what follows should stay flat, since the engine allocates nothing per tick and
the recorder holds two fixed blocks whatever the run length (docs/design.md §5, §8).

This is a benchmark, not a test (``tests/test_trace_faults.py`` runs a short soak in the slow
tests, with a bound on the growth).

Usage::

    python tools/soak.py [--ticks 1000000] [--every 100000] [--backend numpy|compiled]
                         [-o TRACE.h5] [--seed S]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import psutil

import neurosim
from neurosim.build import build
from neurosim.runner import make_recorder
from neurosim.simulator import Simulator

ROOT = Path(__file__).resolve().parents[1]
SYSTEM = ROOT / "systems" / "synthant.yaml"
MIB = 1 << 20


def soak(out: Path, ticks: int, every: int, backend: str | None = None, seed: int = 1,
         report: Callable[[int, float, float], None] | None = None) -> list[tuple[int, int]]:
    """Run the ant for ``ticks`` ticks recording to ``out``; return ``(tick, rss)`` samples.

    Parameters
    ----------
    out : Path
        The trace file.
    ticks, every : int
        Run length, and the ticks between two RSS samples (the first is taken after the
        first ``every`` ticks).
    backend : str, optional
        ``"numpy"`` or ``"compiled"`` (default: the system's).
    seed : int
        System seed.
    report : callable, optional
        Called with (tick, RSS in bytes, seconds since the start) at every sample.

    Returns
    -------
    list of (int, int)
        The samples: tick and resident set size in bytes.
    """
    spec = neurosim.load(SYSTEM, ["episodes.count=1000000", f"seed={seed}"])
    built = build(spec, backend=backend)
    sim = Simulator(built)
    rec = make_recorder(built, out)
    proc = psutil.Process()
    samples: list[tuple[int, int]] = []
    t0 = time.perf_counter()
    rec.open()
    try:
        while sim.tick < ticks:
            if sim.run(min(every, ticks - sim.tick), rec) != "done":
                raise RuntimeError(f"the run ended at tick {sim.tick}, before {ticks}")
            samples.append((sim.tick, proc.memory_info().rss))
            if report is not None:
                report(sim.tick, samples[-1][1], time.perf_counter() - t0)
        sim.finish()
    finally:
        rec.close({"status": "complete", "ticks_run": sim.tick})
    return samples


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ticks", type=int, default=1_000_000)
    ap.add_argument("--every", type=int, default=100_000)
    ap.add_argument("--backend", choices=("numpy", "compiled"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("-o", "--output", type=Path, help="trace file (default: a temporary one)")
    args = ap.parse_args(argv)

    def report(tick: int, rss: float, seconds: float) -> None:
        print(f"tick {tick:>9}  rss {rss / MIB:8.1f} MiB  {seconds:7.1f} s", flush=True)

    with tempfile.TemporaryDirectory() as tmp:
        out = args.output or Path(tmp) / "soak.h5"
        samples = soak(out, args.ticks, args.every, args.backend, args.seed, report)
        size = out.stat().st_size
    (_, start), (_, end) = samples[0], samples[-1]
    print(f"start rss {start / MIB:.1f} MiB (tick {samples[0][0]}), end rss {end / MIB:.1f} MiB "
          f"(tick {samples[-1][0]}), growth {(end - start) / MIB:+.1f} MiB; "
          f"trace {size / MIB:.1f} MiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
