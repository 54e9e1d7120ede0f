r"""Population codes of the SyntheticAnt: angles and vectors carried by rings of cells.

Every code here is a function of arrays and scalars, shared by the sensors (the compass and the
retina's hue channels), the contextual memory (HDA sets) and the contextual module (its input
and target ports). A ring of ``n`` cells has the preferred directions

.. math:: \varphi_j = 2\pi j / n, \qquad u_j = (\cos\varphi_j, \sin\varphi_j), \quad j = 0..n-1,

counter-clockwise from +x. For ``n >= 3`` the ring is balanced, :math:`\sum_j u_j = 0` and
:math:`\sum_j u_j u_j^\top = (n/2) I`, which makes every population-vector decode below exact
and blind to a common offset of the cells.

Codes
-----
:func:`angle_code` / :func:`decode_angle`
    An angle θ as :math:`c_j = (1 + \cos(\theta - \varphi_j))/2` in [0, 1] (the compass).
:func:`vector_code` / :func:`decode_vector`
    A 2-vector v of length D at angle φ as :math:`h_j = u_j \cdot v = D\cos(\varphi - \varphi_j)`
    (home vector, HDA sets, target ports); decoded as :math:`(2/n) \sum_j h_j u_j`.
:func:`von_mises_code`
    A bump on a ring of channels (the hue channels), L1-normalised.
:func:`centroid_angle`
    The circular centroid of a profile over ``n`` equal sectors of the full turn (a bearing).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

TWO_PI = 2.0 * np.pi

FloatArray = NDArray[np.float64]


@lru_cache(maxsize=16)
def preferred_angles(n: int) -> FloatArray:
    """Return the preferred directions φ_j = 2πj/n of an ``n``-cell ring (rad).

    Cached and read-only: the codes are written and decoded every tick.
    """
    phi = TWO_PI * np.arange(n) / n
    phi.flags.writeable = False
    return phi


@lru_cache(maxsize=16)
def directions(n: int) -> FloatArray:
    """Return the ``(n, 2)`` unit vectors u_j = (cos φ_j, sin φ_j) of an ``n``-cell ring.

    Cached and read-only, like :func:`preferred_angles`.
    """
    phi = preferred_angles(n)
    u = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    u.flags.writeable = False
    return u


def angle_code(theta: float, n: int, out: FloatArray | None = None) -> FloatArray:
    r"""Encode an angle as the non-negative cosine code c_j = (1 + cos(θ − φ_j))/2.

    Parameters
    ----------
    theta : float
        The angle (rad).
    n : int
        Number of cells.
    out : numpy.ndarray, optional
        ``(n,)`` array to write into (an output port), saving a copy.

    Returns
    -------
    numpy.ndarray
        ``(n,)`` code in [0, 1]: 1 at the cell preferring θ, 0 opposite it.
    """
    v = np.subtract(theta, preferred_angles(n), out=out)
    np.cos(v, out=v)
    v *= 0.5
    v += 0.5
    return v


def decode_angle(code: ArrayLike) -> float:
    r"""Decode an angle from a cosine code (:func:`angle_code`) by the population vector.

    Notes
    -----
    θ = atan2(Σ_j c̃_j sin φ_j, Σ_j c̃_j cos φ_j) with c̃ = c − mean(c): the offset 1/2 of the
    code carries no direction, and removing it keeps the sums small. Exact for n ≥ 3.

    Returns
    -------
    float
        θ in (−π, π].
    """
    c = np.asarray(code, dtype=float)
    x, y = (c - c.mean()) @ directions(c.size)
    return math.atan2(float(y), float(x))


def vector_code(v: ArrayLike, n: int, out: FloatArray | None = None) -> FloatArray:
    r"""Encode a 2-vector as h_j = u_j · v = D cos(φ − φ_j) (D, φ: its length and angle).

    Parameters
    ----------
    v : array_like
        The ``(2,)`` vector.
    n : int
        Number of cells.
    out : numpy.ndarray, optional
        ``(n,)`` array to write into (an output port), saving a copy.

    Returns
    -------
    numpy.ndarray
        ``(n,)`` code; the zero vector gives all zeros.
    """
    # ndarray.dot: the BLAS product matmul makes, without the ufunc dispatch (half the time)
    return directions(n).dot(np.asarray(v, dtype=float), out=out)


def decode_vector(a: ArrayLike, out: FloatArray | None = None) -> FloatArray:
    r"""Decode a vector code (or a sum of codes) into a 2-vector.

    Parameters
    ----------
    a : array_like
        ``(..., n)`` code(s); the last axis is the ring, leading axes are decoded independently.
    out : numpy.ndarray, optional
        ``(..., 2)`` array to write into (a per-tick buffer), saving the result's allocation.

    Notes
    -----
    vec(a) = (2/n)·Σ_j a_j·u_j, exact for n ≥ 3 and blind to a common offset of the cells
    (Σ_j u_j = 0), so an accumulator's path-length term cancels.

    Returns
    -------
    numpy.ndarray
        ``(..., 2)`` vectors.
    """
    a = np.asarray(a, dtype=float)
    n = a.shape[-1]
    u = directions(n)
    # one code (the per-tick case): ndarray.dot, the same BLAS product as matmul, half the time
    v = a.dot(u, out=out) if a.ndim == 1 else np.matmul(a, u, out=out)
    v *= 2.0 / n  # (2/n)·x_k element by element, as (2/n) * (a @ u) would
    return v


def von_mises_code(x: ArrayLike, channels: int, kappa: float) -> FloatArray:
    r"""Von Mises bump code of ``channels`` cells, L1-normalised per value.

    ``c_k(x) = exp(kappa (cos(2 pi (x - k/K)) - 1)) / sum_j exp(kappa (cos(2 pi (x - j/K)) - 1))``
    with ``x`` in turns and channel ``k`` centred at ``k/K`` turns: each value contributes
    exactly 1 in total. (The ``- 1`` keeps the exponent <= 0, so nothing overflows.)

    Parameters
    ----------
    x : array_like
        ``(m,)`` values as fractions of a turn (e.g. hues).
    channels : int
        Number of channels ``K``.
    kappa : float
        Concentration. With 24 channels (15 deg), 100 gives 93.8 % + 2 x 3.1 % for a value on
        a channel centre and 2 x 49.9 % for one between two channels: >= 96.9 % of any
        value's mass lies in its best pair of adjacent channels, >= 99.9 % in the best three.

    Returns
    -------
    numpy.ndarray
        ``(m, K)`` code, rows summing to 1.
    """
    h = np.asarray(x, dtype=float).reshape(-1, 1)
    c = h - np.arange(channels) / channels
    c *= TWO_PI
    np.cos(c, out=c)
    c -= 1.0
    c *= kappa
    np.exp(c, out=c)
    c /= c.sum(axis=1, keepdims=True)
    return c


@lru_cache(maxsize=16)
def _sector_trig(n: int) -> tuple[FloatArray, FloatArray]:
    """Return sin and cos of the sector centres β_i = −π + (i + 1/2)·2π/n (read-only)."""
    beta = -np.pi + (np.arange(n) + 0.5) * 2.0 * np.pi / n
    s, c = np.sin(beta), np.cos(beta)
    s.flags.writeable = c.flags.writeable = False
    return s, c


def centroid_angle(profile: ArrayLike) -> float | None:
    r"""Circular centroid of a profile over ``n`` equal sectors of the full turn.

    Sector i is centred at β_i = −π + (i + 1/2)·2π/n (sector 0 just clockwise of straight
    back, as the camera's pixels and sectors are ordered), and the centroid is
    atan2(Σ_i b_i sin β_i, Σ_i b_i cos β_i).

    Returns
    -------
    float or None
        The angle in (−π, π], or None when no sector is positive.
    """
    b = np.asarray(profile, dtype=float)
    if not (b > 0).any():
        return None
    s, c = _sector_trig(b.size)
    return math.atan2(float(b @ s), float(b @ c))
