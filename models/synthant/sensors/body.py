"""The robot's senses of its own body: the odometric step and disc contact."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def step_length(dx: float, dy: float, heading_mid: float) -> float:
    """Odometric step: the displacement projected on the (mid-tick) heading.

    While the robot slides along a wall this is smaller than the commanded step, as wheel
    slip would make it; driving backwards gives a negative step (docs/model.md §10.4).
    """
    return dx * np.cos(heading_mid) + dy * np.sin(heading_mid)


def discs_touch(p: Sequence[float], r1: float, q: Sequence[float], r2: float) -> bool:
    """Whether discs ``(p, r1)`` and ``(q, r2)`` overlap or touch."""
    dx = p[0] - q[0]
    dy = p[1] - q[1]
    return dx * dx + dy * dy <= (r1 + r2) ** 2
