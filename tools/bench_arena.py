"""Micro-benchmark of the ``synthant.arena`` module: the per-tick cost of ``step()`` and its parts.

Usage::

    .venv/bin/python tools/bench_arena.py [--ticks 20000] [--repeat 5] [--layout A|C|both]
                                          [--sensing numpy|compiled|both]

Reports, per layout and sensing (the compiled kernel, the numpy sensors it replaced, or both
side by side, their repeats interleaved so that the load of a shared machine falls on both), the
best (minimum) over repeats of

* ``step``    : whole ``Arena.step`` calls (physics + sensors + bookkeeping),
* ``physics`` : the pymunk part of them (``World.drive``: joints and ``substeps`` steps),
* ``sensors`` : the sensing part (``_sense``: camera, colour map, proximity, compass,
  odometry, odour, contact),
* ``rest``    : ``step - physics - sensors`` (motor rates, noise, pose, the goal check),

in microseconds of CPU time per tick, with the step's calls per second. The parts are timed
inside the stepping loop, so the robot's poses are those of the step (a second pass: their
shares of it are applied to the untimed pass). The robot drives a deterministic
wander (the motor pattern changes every 50 ticks) so walls and landmarks come into view and
contact. The minimum is the least disturbed by other load on a shared machine.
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
from synthant.arena.sensing import make_sensing  # noqa: E402
from synthant.world import World  # noqa: E402

from neurosim.modules import ModuleContext  # noqa: E402
from neurosim.plugin import HAVE_NUMBA  # noqa: E402


def make(layout: str, sensing: str) -> tuple[Arena, dict]:
    ctx = ModuleContext(name="arena", dt=1 / 30, rng=np.random.default_rng(0))
    arena = Arena(ArenaParams(arena={"kind": layout}, end_on_goal=False), ctx)
    arena._sensing = make_sensing(arena.params, arena.layout, compiled=sensing == "compiled")
    arena.on_episode_start(0)  # the landmarks into the sensing chosen
    outputs = {k: np.zeros(p.size) for k, p in arena.outputs.items()}
    arena.init(outputs)
    return arena, outputs


def motor_pattern(n: int) -> np.ndarray:
    rng = np.random.default_rng(1)
    blocks = rng.uniform(0, 1, (n // 50 + 1, 4)) * np.array([1.0, 0.2, 0.6, 0.6])
    return np.repeat(blocks, 50, axis=0)[:n]


def _timed(fn, acc: list[float]):
    clock = time.perf_counter

    def wrapper(*args, **kw):
        t0 = clock()
        try:
            return fn(*args, **kw)
        finally:
            acc[0] += clock() - t0

    return wrapper


def run(layout: str, sensing: str, motors: np.ndarray) -> dict[str, float]:
    """One timed pass of ``len(motors)`` ticks: seconds per tick of the step and its parts."""
    arena, outputs = make(layout, sensing)
    ticks = len(motors)
    physics, sensors = [0.0], [0.0]
    inputs = {"motor": motors[0]}
    t0 = time.process_time()  # CPU time: a loaded machine's waits are not counted
    for m in motors:
        inputs["motor"] = m
        arena.step(inputs, outputs)
    plain = (time.process_time() - t0) / ticks

    arena, outputs = make(layout, sensing)
    drive = World.drive
    World.drive = _timed(drive, physics)
    arena._sense = _timed(arena._sense, sensors)
    try:
        t0 = time.perf_counter()
        for m in motors:
            inputs["motor"] = m
            arena.step(inputs, outputs)
        timed = time.perf_counter() - t0
    finally:
        World.drive = drive
    # the timers' own cost is in the timed run only: apply its shares to the plain step
    share = plain * ticks / timed
    return {"step": plain, "physics": physics[0] / ticks * share,
            "sensors": sensors[0] / ticks * share,
            "rest": plain - (physics[0] + sensors[0]) / ticks * share}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--layout", choices=["A", "C", "both"], default="both")
    ap.add_argument("--sensing", choices=["numpy", "compiled", "both"],
                    default="both" if HAVE_NUMBA else "numpy")
    a = ap.parse_args()
    if a.sensing != "numpy" and not HAVE_NUMBA:
        ap.error("numba is not installed: the kernel would run uncompiled; use --sensing numpy")
    print(f"python {platform.python_version()}, numpy {np.__version__}, "
          f"{platform.processor() or platform.machine()}")
    motors = motor_pattern(a.ticks)
    kinds = ["numpy", "compiled"] if a.sensing == "both" else [a.sensing]
    for layout in (["A", "C"] if a.layout == "both" else [a.layout]):
        for kind in kinds:  # compile (or load the cached kernel) before timing
            run(layout, kind, motors[:100])
        res: dict[str, list[dict[str, float]]] = {k: [] for k in kinds}
        for _ in range(a.repeat):
            for kind in kinds:
                res[kind].append(run(layout, kind, motors))
        best = {k: {part: min(r[part] for r in v) for part in v[0]} for k, v in res.items()}
        for kind, r in best.items():
            print(f"arena {layout}, {kind:8s} sensing: " + ", ".join(
                f"{part} {v * 1e6:6.1f} us" for part, v in r.items())
                + f"  ({1 / r['step']:6.0f} steps/s)")
        if len(kinds) == 2:
            n, c = best["numpy"], best["compiled"]
            print(f"arena {layout}, numpy / compiled: step {n['step'] / c['step']:.2f}x, "
                  f"sensors {n['sensors'] / c['sensors']:.1f}x")


if __name__ == "__main__":
    main()
