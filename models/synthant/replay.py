"""Recorded trajectories for the arena's replay mode.

A track is a CSV file with a header row naming at least the columns ``t`` (s), ``x``, ``y`` (m)
and ``heading`` (rad, allocentric, counter-clockwise from +x; it may be wrapped or not). Other
columns are ignored. Times must increase strictly. In replay mode the arena drives the robot
along the track, resampled at the tick length by linear interpolation (headings are unwrapped
first, so a turn through +-pi interpolates the short way), so that the sensors report exactly
the perception along it: the seed paper fed the SyntheticAnt a real ant's recorded path.

A relative path is taken relative to the current working directory (where ``neurosim run``
was started), an absolute path as it is. :data:`EXAMPLE_TRACK` is the shipped example.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from neurosim.plugin import ConfigError

#: an ant-like outbound path in arena A (made by ``tools/make_example_track.py``)
EXAMPLE_TRACK = Path(__file__).resolve().parent / "data" / "example_track.csv"

COLUMNS = ("t", "x", "y", "heading")


@dataclass
class Track:
    """A recorded trajectory.

    Attributes
    ----------
    t, x, y, heading : numpy.ndarray
        ``(K,)`` samples; ``heading`` is unwrapped.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray

    @property
    def duration(self) -> float:
        """Time from the first to the last sample (s)."""
        return float(self.t[-1] - self.t[0])

    def at(self, time: ArrayLike) -> np.ndarray:
        """Interpolated ``(x, y, heading)`` at ``time`` (s, same clock as ``t``), held at the ends.

        Returns
        -------
        numpy.ndarray
            ``(3,)`` for a scalar time or ``(n, 3)`` for an array of times.
        """
        tt = np.asarray(time, dtype=float)
        return np.stack([np.interp(tt, self.t, v) for v in (self.x, self.y, self.heading)], -1)

    def resample(self, dt: float) -> np.ndarray:
        """Poses at ``t0 + k dt`` for ``k = 0 .. floor(duration / dt)``, shape ``(K, 3)``."""
        n = int(np.floor(self.duration / dt + 1e-9)) + 1
        return self.at(self.t[0] + dt * np.arange(n))


def resolve(path: str | Path) -> Path:
    """Resolve a track path: absolute as given, relative to the current working directory."""
    p = Path(path).expanduser()
    return p if p.is_absolute() else Path.cwd() / p


def load_track(path: str | Path) -> Track:
    """Read a track CSV, raising :class:`~neurosim.errors.ConfigError` on any problem."""
    p = resolve(path)
    try:
        with open(p, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(row for row in fh if not row.lstrip().startswith("#")))
    except OSError as exc:
        raise ConfigError(f"cannot read replay track '{p}': {exc.strerror or exc}") from None
    if not rows:
        raise ConfigError(f"replay track '{p}' is empty")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise ConfigError(f"replay track '{p}' lacks column(s) {', '.join(missing)}; "
                          f"the header must name {', '.join(COLUMNS)}")
    cols = [header.index(c) for c in COLUMNS]
    data = []
    for k, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue
        try:
            data.append([float(row[c]) for c in cols])
        except (ValueError, IndexError):
            raise ConfigError(
                f"{p}:{k}: expected numbers in columns {', '.join(COLUMNS)}") from None
    a = np.array(data, dtype=float).reshape(-1, 4)
    if len(a) < 2:
        raise ConfigError(f"replay track '{p}' needs at least two rows")
    if not np.all(np.isfinite(a)):
        raise ConfigError(f"replay track '{p}' contains non-finite values")
    if np.any(np.diff(a[:, 0]) <= 0):
        raise ConfigError(f"replay track '{p}': times in column t must increase strictly")
    return Track(a[:, 0].copy(), a[:, 1].copy(), a[:, 2].copy(), np.unwrap(a[:, 3]))
