"""The missing check's distances |position − p_exp| as one compiled call (docs/model.md §2.6).

The check runs every tick over every expectation; one kernel call replaces a numpy call per
landmark. The distance is the C library's ``hypot``, which ``np.hypot`` and numba's
``math.hypot`` both call; Python's own ``math.hypot`` rounds differently in the last bit, so
the uncompiled kernel calls ``np.hypot`` and both paths give the same bits.
"""

from __future__ import annotations

import numpy as np

from neurosim.plugin import jit


@jit
def distances(x: float, y: float, points: np.ndarray, out: np.ndarray) -> None:
    """Write ``out[j] = hypot(x − points[j, 0], y − points[j, 1])`` for every row of ``points``.

    Parameters
    ----------
    x, y : float
        The position (PI frame).
    points : numpy.ndarray
        ``(k, 2)`` float64 points.
    out : numpy.ndarray
        ``(k,)`` float64 buffer.
    """
    for j in range(points.shape[0]):
        out[j] = np.hypot(x - points[j, 0], y - points[j, 1])
