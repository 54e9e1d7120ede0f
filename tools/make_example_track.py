"""Generate ``models/synthant/data/example_track.csv``: an ant-like outbound path in arena A.

Usage::

    .venv/bin/python tools/make_example_track.py [-o PATH]

The path runs from the arena-A nest (0.4, 0.5) to the feeder 2.5 m away at 35 deg, as a
goal-directed correlated random walk: the walker steers (gain 1.0 /s) towards the feeder's
direction plus Ornstein-Uhlenbeck heading noise (sd 45 deg, tau 1.5 s), its speed
fluctuates around 0.15 m/s, and now and then it pauses for a moment and scans (turns on the
spot), as foraging ants do. It stops at feeder contact. Samples every 0.05 s (20 Hz), a few
hundred rows; the seed is fixed, so the file is reproducible bit for bit.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "models" / "synthant" / "data" / "example_track.csv"

NEST = np.array([0.4, 0.5])
FEEDER = NEST + 2.5 * np.array([math.cos(math.radians(35)), math.sin(math.radians(35))])
DT = 0.05
SEED = 2010


def make_track(seed: int = SEED) -> np.ndarray:
    """Return the ``(K, 4)`` rows ``t, x, y, heading`` of the track."""
    rng = np.random.default_rng(seed)
    pos = NEST.copy()
    heading = math.radians(35) + rng.normal(0.0, 0.5)
    ou = 0.0
    sd, tau = math.radians(45.0), 1.5
    pause = 0.0
    rows = [(0.0, pos[0], pos[1], heading)]
    t = 0.0
    # feeder contact: robot (0.035 m) touches the feeder disc (0.05 m)
    while np.linalg.norm(pos - FEEDER) > 0.08 and t < 60.0:
        t += DT
        ou += -ou * DT / tau + sd * math.sqrt(2.0 * DT / tau) * rng.normal()
        if pause > 0.0:
            pause -= DT
            heading += 1.2 * DT * math.copysign(1.0, ou)  # scanning turn on the spot
            speed = 0.0
        else:
            if rng.random() < 0.01:
                pause = rng.uniform(0.3, 1.0)
            # steer towards the feeder direction plus the OU heading noise
            to_goal = math.atan2(FEEDER[1] - pos[1], FEEDER[0] - pos[0])
            heading += 1.0 * math.remainder(to_goal + ou - heading, 2 * math.pi) * DT
            speed = max(0.05, 0.15 + 0.03 * rng.normal())
        pos = np.clip(pos + speed * DT * np.array([math.cos(heading), math.sin(heading)]),
                      0.1, 2.9)
        rows.append((t, pos[0], pos[1], math.remainder(heading, 2 * math.pi)))
    return np.array(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", type=Path, default=OUT)
    a = ap.parse_args()
    rows = make_track()
    a.output.parent.mkdir(parents=True, exist_ok=True)
    with open(a.output, "w", encoding="utf-8") as fh:
        fh.write("# ant-like outbound path in arena A, made by tools/make_example_track.py\n")
        fh.write("t,x,y,heading\n")
        for t, x, y, h in rows:
            fh.write(f"{t:.2f},{x:.5f},{y:.5f},{h:.5f}\n")
    print(f"wrote {len(rows)} rows to {a.output}")


if __name__ == "__main__":
    main()
