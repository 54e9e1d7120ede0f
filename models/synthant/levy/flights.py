r"""Flight lengths of the Lévy walk: the truncated power law of eq. 11 (docs/model.md §3.2).

:func:`levy_lengths` draws lengths by inverse transform; :func:`levy_cdf`, :func:`levy_median`,
:func:`levy_fisher_information` and :func:`levy_mle_mu` are the analytic law and its
maximum-likelihood exponent, for the sanity tests of §4.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike


def levy_lengths(
    rng: np.random.Generator,
    n: int | None = None,
    mu: float = 2.0,
    l_min: float = 0.05,
    l_max: float = 1.5,
) -> np.ndarray | float:
    r"""Draw flight lengths from the truncated power law of eq. 11.

    Notes
    -----
    P(l) ∝ l^{−μ} on [l_min, l_max]; by inverse transform with u ~ U(0, 1) (docs/model.md §3.2)::

        l = l_min · (1 − u·(1 − (l_min/l_max)^{μ−1}))^{−1/(μ−1)}

    which is l = l_min / (1 − u·(1 − l_min/l_max)) for μ = 2. μ = 1 (which the truncation makes
    normalisable) is log-uniform, l = l_min·(l_max/l_min)^u.

    Parameters
    ----------
    rng : numpy.random.Generator
        The random stream (one uniform per length).
    n : int, optional
        Number of lengths; ``None`` returns one float.
    mu, l_min, l_max : float
        Exponent (1 ≤ μ ≤ 3 in the paper) and truncation (m), 0 < l_min < l_max.

    Returns
    -------
    numpy.ndarray or float
        Lengths in [l_min, l_max] (m).
    """
    if not 0.0 < l_min < l_max:
        raise ValueError(f"need 0 < l_min < l_max, got {l_min}, {l_max}")
    u = rng.random(n)
    if mu == 1.0:
        out = l_min * (l_max / l_min) ** u
    else:
        k = mu - 1.0
        out = l_min * (1.0 - u * (1.0 - (l_min / l_max) ** k)) ** (-1.0 / k)
    # rounding can put u ~ 1 a hair outside the support
    out = np.clip(out, l_min, l_max)
    return float(out) if n is None else out


def levy_cdf(x: ArrayLike, mu: float = 2.0, l_min: float = 0.05, l_max: float = 1.5
             ) -> np.ndarray:
    r"""Return the CDF of the truncated power law.

    F(x) = (l_min^{1−μ} − x^{1−μ}) / (l_min^{1−μ} − l_max^{1−μ}); for μ = 1,
    F(x) = ln(x/l_min) / ln(l_max/l_min). Clipped to [0, 1] outside the support.
    """
    xc = np.clip(np.asarray(x, dtype=float), l_min, l_max)
    if mu == 1.0:
        return np.log(xc / l_min) / math.log(l_max / l_min)
    s = 1.0 - mu
    return (l_min**s - xc**s) / (l_min**s - l_max**s)


def levy_median(mu: float = 2.0, l_min: float = 0.05, l_max: float = 1.5) -> float:
    """Median of the truncated power law: the inverse transform at u = 1/2 (0.0968 m by default)."""
    if mu == 1.0:
        return l_min * math.sqrt(l_max / l_min)
    k = mu - 1.0
    return l_min * (1.0 - 0.5 * (1.0 - (l_min / l_max) ** k)) ** (-1.0 / k)


def levy_fisher_information(mu: float = 2.0, l_min: float = 0.05, l_max: float = 1.5) -> float:
    r"""Fisher information of μ per draw: Var[ln l] (the law is an exponential family in ln l).

    I(μ) = −d²/dμ² ln Z(μ), Z(μ) = ∫ l^{−μ} dl over [l_min, l_max]; the s.e. of the MLE on n
    draws is 1/√(n·I). Untruncated, I = 1/(μ−1)²; the truncation lowers it.
    """
    a, b = math.log(l_min), math.log(l_max)
    if mu == 1.0:
        return (b - a) ** 2 / 12.0  # ln l is uniform
    k = mu - 1.0
    # ln Z = −ln k + ln(e^{−k a} − e^{−k b}); its second derivative in k, with D = b − a
    d = b - a
    return 1.0 / k**2 - d**2 * math.exp(-k * d) / (1.0 - math.exp(-k * d)) ** 2


def levy_mle_mu(samples: ArrayLike, l_min: float = 0.05, l_max: float = 1.5) -> float:
    r"""Maximum-likelihood μ of the truncated power law with known bounds.

    Solves d/dμ [−n ln Z(μ) − μ Σ ln l] = 0, i.e. E_μ[ln l] = mean(ln l), by bracketing in
    μ ∈ (1 + 1e-9, 10). E_μ[ln l] decreases monotonically in μ.
    """
    from scipy.optimize import brentq

    target = float(np.mean(np.log(np.asarray(samples, dtype=float))))
    a, b = math.log(l_min), math.log(l_max)

    def mean_log(mu: float) -> float:
        k = mu - 1.0
        if abs(k) < 1e-9:
            return 0.5 * (a + b)
        # E[ln l] = −d ln Z / dμ with Z = (e^{−k a} − e^{−k b}) / k
        ea, eb = math.exp(-k * a), math.exp(-k * b)
        return (a * ea - b * eb) / (ea - eb) + 1.0 / k

    return float(brentq(lambda m: mean_log(m) - target, 1.0 + 1e-6, 10.0, xtol=1e-12))
