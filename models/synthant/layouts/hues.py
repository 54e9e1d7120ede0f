"""Landmark hues: the evenly spaced defaults, snapped to hue-channel centres, and their checks."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def default_hues(n: int) -> np.ndarray:
    """Evenly spaced hues ``(j + 1/2) 2 pi / n``: distinct, and never exactly 0."""
    return (np.arange(n) + 0.5) * (2.0 * np.pi / max(n, 1))


def snapped_hues(n: int, step_deg: float) -> np.ndarray:
    """Default hues moved to the nearest multiple of ``step_deg`` (0: unchanged), in rad.

    Halves round up (``floor(x + 1/2)``), so the result does not depend on numpy's
    round-half-to-even; a hue that would land on 0 moves one step up (0 means "no landmark"
    in the camera's hue image).
    """
    h = default_hues(n)
    if step_deg <= 0:
        return h
    step = math.radians(step_deg)
    k = np.floor(h / step + 0.5)
    k = np.where(np.mod(k * step, 2.0 * np.pi) < 1e-12, k + 1, k)
    return np.mod(k * step, 2.0 * np.pi)


def resolve_hues(hues_deg: Sequence[float] | None, n: int,
                 step_deg: float = 0.0) -> np.ndarray:
    """Return ``n`` hues (rad, in [0, 2 pi)): ``hues_deg`` if given, else the snapped defaults."""
    if hues_deg is None:
        return snapped_hues(n, step_deg)
    return np.mod(np.deg2rad(np.asarray(hues_deg, dtype=float)), 2.0 * np.pi)


def check_hues(hues: Sequence[float] | None, names: Sequence[str], step_deg: float) -> None:
    """One hue per landmark if given; else the default hues must stay distinct when snapped."""
    if hues is not None:
        if len(hues) != len(names):
            raise ValueError(f"hues_deg has {len(hues)} entries for {len(names)} landmarks")
    elif len(np.unique(np.round(snapped_hues(len(names), step_deg), 9))) < len(names):
        raise ValueError(f"{len(names)} landmarks do not get distinct hues on a {step_deg} deg "
                         "grid; give hues_deg")
