"""Statistics shared by the experiments: the "holds" rule of docs/model.md §4 and skewness.

Spec §4: a criterion *holds* if it holds for the median over seeds and in at least 80 % of the
seeds, unless stated otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

SEED_SHARE = 0.8


def finite_or_none(x: float) -> float | None:
    """Return a JSON-safe float (NaN and inf become ``None``)."""
    x = float(x)
    return x if math.isfinite(x) else None


def passes(value: float, test: Callable[[float], bool]) -> bool:
    """Whether one seed meets a criterion: its value is finite and passes ``test``.

    A NaN (a seed that could not be evaluated) fails; :func:`criterion` counts seeds with it,
    and the failing-seed causes ask it of one seed.
    """
    return math.isfinite(value) and bool(test(value))


def criterion(values: Sequence[float], test: Callable[[float], bool], what: str,
              share: float = SEED_SHARE, median_test: bool = True) -> dict[str, Any]:
    """Evaluate a per-seed criterion with the §4 rule.

    Parameters
    ----------
    values : sequence of float
        One value per seed (NaN: the seed could not be evaluated; it counts as a failure).
    test : callable
        ``test(value) -> bool``: whether the criterion holds for one value.
    what : str
        Human-readable statement of the criterion, e.g. ``"TRT(22) / baseline >= 2"``.
    share : float
        Share of seeds in which it must hold (0.8).
    median_test : bool
        Also require ``test(median)`` (the §4 rule); ``False`` for share-only criteria.

    Returns
    -------
    dict
        ``what``, ``value`` (median), ``iqr`` ([q1, q3]), ``share`` (fraction of seeds where it
        holds), ``n_seeds``, ``holds``.
    """
    v = np.asarray(values, dtype=float)
    ok = np.array([passes(float(x), test) for x in v], dtype=bool)
    finite = v[np.isfinite(v)]
    med = float(np.median(finite)) if finite.size else math.nan
    q1, q3 = (np.percentile(finite, [25, 75]) if finite.size else (math.nan, math.nan))
    frac = float(ok.mean()) if v.size else 0.0
    holds = frac >= share and (not median_test or (math.isfinite(med) and bool(test(med))))
    return {"what": what, "value": finite_or_none(med),
            "iqr": [finite_or_none(q1), finite_or_none(q3)], "share": frac,
            "n_seeds": int(v.size), "holds": bool(holds)}


def report(what: str, value: Any, holds: bool | None, **extra: Any) -> dict[str, Any]:
    """Make a criterion record computed another way (a test over pooled data, or reported only)."""
    return {"what": what, "value": value, "holds": holds, **extra}


def skewness(x: ArrayLike) -> float:
    """Return the population skewness g1 = m3 / m2^(3/2) (model.md §4.1), 0 if constant."""
    x = np.asarray(x, dtype=float).ravel()
    if np.all(x == x[0]):  # exactly constant (rounding would leave m2 ~ 1e-34 otherwise)
        return 0.0
    d = x - x.mean()
    m2 = float(np.mean(d * d))
    if m2 == 0.0:
        return 0.0
    return float(np.mean(d ** 3) / m2 ** 1.5)
