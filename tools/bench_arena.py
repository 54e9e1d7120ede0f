"""Micro-benchmark of the ``synthant.arena`` module: ``step()`` calls per second.

Usage::

    .venv/bin/python tools/bench_arena.py [--ticks 20000] [--repeat 5] [--layout A|C|both]

Reports, per layout, the best (minimum) over repeats of

* ``step``     : whole ``Arena.step`` calls per second (physics + sensors + bookkeeping),
* ``physics``  : the motor/physics phase alone (``_move``: noise, joints, ``substeps`` steps),
* ``sensors``  : the sensing phase alone (``_sense``: camera, proximity, compass, odometry,
  odour, contact),

as microseconds per call and calls per second. The robot drives a deterministic wander (the
motor pattern changes every 50 ticks) so walls and landmarks come into view and contact.
The minimum is the least disturbed by other load on a shared machine.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "models"), str(ROOT)]

from synthant.arena import Arena, ArenaParams  # noqa: E402

from neurosim.modules import ModuleContext  # noqa: E402


def make(layout: str) -> tuple[Arena, dict]:
    ctx = ModuleContext(name="arena", dt=1 / 30, rng=np.random.default_rng(0))
    arena = Arena(ArenaParams(arena={"kind": layout}, end_on_goal=False), ctx)
    outputs = {k: np.zeros(p.size) for k, p in arena.outputs.items()}
    arena.init(outputs)
    arena.on_episode_start(0)
    return arena, outputs


def motor_pattern(n: int) -> np.ndarray:
    rng = np.random.default_rng(1)
    blocks = rng.uniform(0, 1, (n // 50 + 1, 4)) * np.array([1.0, 0.2, 0.6, 0.6])
    return np.repeat(blocks, 50, axis=0)[:n]


def bench(layout: str, ticks: int, repeat: int) -> dict[str, float]:
    motors = motor_pattern(ticks)
    res: dict[str, list[float]] = {"step": [], "physics": [], "sensors": []}
    for _ in range(repeat):
        arena, outputs = make(layout)
        inputs = {"motor": motors[0]}
        t0 = time.perf_counter()
        for m in motors:
            inputs["motor"] = m
            arena.step(inputs, outputs)
        res["step"].append((time.perf_counter() - t0) / ticks)

        arena, outputs = make(layout)
        noise = np.zeros(arena._noise_cols)
        t0 = time.perf_counter()
        for m in motors:
            arena._move(m, noise)
        res["physics"].append((time.perf_counter() - t0) / ticks)

        x, y, th = arena._last
        t0 = time.perf_counter()
        for _ in range(ticks):
            arena._sense(x, y, th, x, y, th, noise)
        res["sensors"].append((time.perf_counter() - t0) / ticks)
    return {k: min(v) for k, v in res.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--layout", choices=["A", "C", "both"], default="both")
    a = ap.parse_args()
    print(f"python {platform.python_version()}, numpy {np.__version__}, "
          f"{platform.processor() or platform.machine()}")
    for layout in (["A", "C"] if a.layout == "both" else [a.layout]):
        r = bench(layout, a.ticks, a.repeat)
        print(f"arena {layout}: " + ", ".join(
            f"{k} {v * 1e6:6.1f} us ({1 / v:8.0f}/s)" for k, v in r.items()))


if __name__ == "__main__":
    main()
