"""Delay and attenuation functions of the synapse distance (IQR ``ClsFunctions.h``, iqr.md §4.4).

Each function maps the distance δ of every synapse of a connection (from
:func:`neurosim.types.connectivity.expand`) to a value f(δ). As a **delay** it becomes an
integer number of ticks d_s >= 0; as an **attenuation** α_s it becomes the gain
g_s = A_max - α_s by which every synapse output is multiplied (docs/iqr.md §3.1 step 5).

The conversions are IQR's, type by type (``(int)round`` is C ``round``: half away from zero,
so 2.5 → 3; it is not the half-even ``lrint`` the geometry uses):

============  ==========================  =================  ============================
type          delay d_s                   attenuation α_s    A_max
============  ==========================  =================  ============================
uniform       (int) value (truncation)    value              1
linear        (int) round(f)              f                  max(min, max)
gaussian      max(0, (int) round(f))      max(0, f)          running max of f (from 0)
block         (int) min / (int) max       min / max          max(min, max)
random        (int) round(f)              f                  1
============  ==========================  =================  ============================

Delay parameters are integers in [0, 1000] as in IQR, so truncation and rounding only matter
for computed values. Each type has three parameter models: ``DelayParams`` and
``AttenuationParams`` with IQR's ranges for that role, and ``Params`` accepting either (the
union of the ranges), which :func:`delays` and :func:`gains` re-validate for their role.

The five types, their role models and the two conversions stay in one file (some 400 lines):
they are one table of semantics, read side by side.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from pydantic import Field, create_model

from ..errors import BuildError
from .base import Params as BaseParams
from .base import coerce_params
from .registry import FUNCTIONS

__all__ = [
    "FunBlock",
    "FunGaussian",
    "FunLinear",
    "FunRandom",
    "FunUniform",
    "Function",
    "attenuations",
    "delays",
    "gains",
    "round_half_away",
]


def round_half_away(f: np.ndarray) -> np.ndarray:
    """C ``round``: to the nearest integer, halves away from zero (2.5 → 3, -2.5 → -3).

    ``floor(f + 0.5)`` would misround 0.49999999999999994; ``f - trunc(f)`` is exact.
    """
    f = np.asarray(f, dtype=np.float64)
    t = np.trunc(f)
    return t + np.where(np.abs(f - t) >= 0.5, np.sign(f), 0.0)


def _trunc_int(f: np.ndarray) -> np.ndarray:
    """C ``(int)`` cast of a double: truncation toward zero."""
    return np.trunc(np.asarray(f, dtype=np.float64)).astype(np.int64)


class Function:
    """Base class of delay/attenuation functions.

    Subclasses define ``Params``, ``DelayParams`` and ``AttenuationParams`` and the static
    methods below; :func:`delays` and :func:`gains` combine them.
    """

    type_name: ClassVar[str]
    Params: ClassVar[type[BaseParams]] = BaseParams
    DelayParams: ClassVar[type[BaseParams]] = BaseParams
    AttenuationParams: ClassVar[type[BaseParams]] = BaseParams

    @staticmethod
    def evaluate(p: Any, dist: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return f(δ) for every synapse distance (float64)."""
        raise NotImplementedError

    @staticmethod
    def to_delay(p: Any, f: np.ndarray) -> np.ndarray:
        """Convert f to integer delays the way IQR does for this type."""
        return round_half_away(f).astype(np.int64)

    @staticmethod
    def to_attenuation(p: Any, f: np.ndarray) -> np.ndarray:
        """Convert f to attenuations the way IQR does for this type."""
        return f

    @staticmethod
    def a_max(p: Any, f: np.ndarray) -> float:
        """Return A_max, IQR's ``max()`` of the attenuation function."""
        return 1.0


def _role_params(fn_cls: type[Function], params: Any, role: str) -> Any:
    model = fn_cls.DelayParams if role == "delay" else fn_cls.AttenuationParams
    return coerce_params(model, params, f"{role} function '{fn_cls.type_name}'")


def delays(
    fn_cls: type[Function], params: Any, dist: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """Return the int64 delay (ticks, >= 0) of every synapse.

    Parameters
    ----------
    fn_cls : type
        A registered function type (``FUNCTIONS.get(name)``).
    params : Params, mapping or None
        Its parameters; re-validated with ``fn_cls.DelayParams`` (integers in [0, 1000]),
        a violation is a :class:`~neurosim.errors.BuildError`.
    dist : numpy.ndarray
        float64 (n,) synapse distances of the whole connection.
    rng : numpy.random.Generator
        Used by ``random`` only (one draw per synapse).
    """
    p = _role_params(fn_cls, params, "delay")
    dist = np.asarray(dist, dtype=np.float64)
    d = fn_cls.to_delay(p, fn_cls.evaluate(p, dist, rng))
    return np.asarray(d, dtype=np.int64)


def attenuations(
    fn_cls: type[Function], params: Any, dist: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, float]:
    """Return ``(alpha, a_max)``: the float64 attenuation of every synapse and A_max.

    Parameters are re-validated with ``fn_cls.AttenuationParams``; see :func:`delays`.
    """
    p = _role_params(fn_cls, params, "attenuation")
    dist = np.asarray(dist, dtype=np.float64)
    f = fn_cls.evaluate(p, dist, rng)
    alpha = np.asarray(fn_cls.to_attenuation(p, f), dtype=np.float64)
    return alpha, float(fn_cls.a_max(p, f))


def gains(
    fn_cls: type[Function], params: Any, dist: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """Return the float64 gain g_s = A_max - α_s of every synapse (docs/iqr.md §3.1 step 5)."""
    alpha, a_max = attenuations(fn_cls, params, dist, rng)
    return a_max - alpha


# ---------------------------------------------------------------------------------------------
# parameter models shared by several types (IQR's ranges)


def _one_value_models(
    name: str,
) -> tuple[type[BaseParams], type[BaseParams], type[BaseParams]]:
    """Return ``(Params, DelayParams, AttenuationParams)`` of a type with one value ``name``.

    The value defaults to 0; as either role a float in [0, 1000], as a delay an int in
    [0, 1000] ticks, as an attenuation a float in [0, 1] (``uniform`` and ``random``).
    """
    either: dict[str, Any] = {name: (float, Field(0.0, ge=0.0, le=1000.0))}
    delay: dict[str, Any] = {name: (int, Field(0, ge=0, le=1000))}
    attenuation: dict[str, Any] = {name: (float, Field(0.0, ge=0.0, le=1.0))}
    return (
        create_model("Params", __base__=BaseParams, __doc__="Parameters of either role.",
                     **either),
        create_model("DelayParams", __base__=BaseParams, __doc__="Parameters as a delay.",
                     **delay),
        create_model("AttenuationParams", __base__=BaseParams,
                     __doc__="Parameters as an attenuation.", **attenuation),
    )


class _MinMax(BaseParams):
    """``min`` and ``max`` of either role: floats in [0, 1000]."""

    min: float = Field(0.0, ge=0.0, le=1000.0)
    max: float = Field(1.0, ge=0.0, le=1000.0)


class _MinMaxDelay(BaseParams):
    """``min`` and ``max`` as a delay: ints in [0, 1000] ticks."""

    min: int = Field(0, ge=0, le=1000)
    max: int = Field(1, ge=0, le=1000)


@FUNCTIONS.register("uniform")
class FunUniform(Function):
    """IQR ``FunUniform``: the same value for every synapse.

    Parameters
    ----------
    value : default 0
        Delay: int in [0, 1000] ticks. Attenuation: float in [0, 1].

    Notes
    -----
    f(δ) = value. Delay (int) value, attenuation value (both clamped at 0, as IQR). A_max = 1,
    so with the default every gain is 1 and every delay 0.
    """

    Params, DelayParams, AttenuationParams = _one_value_models("value")

    @staticmethod
    def evaluate(p: Any, dist: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return ``value`` for every synapse."""
        return np.full(dist.shape, float(p.value))

    @staticmethod
    def to_delay(p: Any, f: np.ndarray) -> np.ndarray:
        """Truncate, clamp at 0 (IQR: ``fValue >= 0 ? (int)fValue : 0``)."""
        return np.where(f >= 0, _trunc_int(f), 0)

    @staticmethod
    def to_attenuation(p: Any, f: np.ndarray) -> np.ndarray:
        """Clamp at 0."""
        return np.where(f >= 0, f, 0.0)


@FUNCTIONS.register("linear")
class FunLinear(Function):
    """IQR ``FunLinear``: linear in δ from ``min`` at δ = 0 to ``max`` at the farthest synapse.

    Parameters
    ----------
    min : default 0
        Delay: int in [0, 1000]. Attenuation: float in [0, 1000].
    max : default 1
        Same ranges.

    Notes
    -----
    f(δ) = (max - min)/δ_max · δ + min, with δ_max the largest synapse distance **of this
    connection**. A_max = max(min, max). IQR divides 0/0 when δ_max = 0 (e.g. a one-to-one
    map: every distance is 0) and gets NaN delays and gains; here that is a
    :class:`~neurosim.errors.BuildError` (use ``uniform`` for distance-free values), also when
    min = max, since the quotient is undefined whatever the numerator.
    """

    class Params(_MinMax):
        """Parameters of ``linear`` (either role)."""

    class DelayParams(_MinMaxDelay):
        """``linear`` as a delay."""

    AttenuationParams = Params

    @staticmethod
    def evaluate(p: Any, dist: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return min + (max - min)·δ/δ_max."""
        if dist.size == 0:
            return np.empty(0)
        dmax = float(dist.max())
        if not dmax > 0.0:
            raise BuildError(
                "linear function: the largest synapse distance of the connection is 0, so "
                "(max - min)/0 is undefined (IQR gives NaN); use 'uniform' instead"
            )
        slope = (float(p.max) - float(p.min)) / dmax
        return slope * dist + float(p.min)

    @staticmethod
    def a_max(p: Any, f: np.ndarray) -> float:
        """Return max(min, max)."""
        return float(max(p.min, p.max))


@FUNCTIONS.register("gaussian")
class FunGaussian(Function):
    """IQR ``FunGaussian``: an *inverted* Gaussian of δ.

    Parameters
    ----------
    min : default 0
        Delay: int in [0, 1000]. Attenuation: float in [-1000, 1000].
    max : default 1
        Same ranges.
    sigma : float in [0, 10], default 0.5
        0 is replaced by 1e-4, as IQR does (its GUI minimum).

    Notes
    -----
    f(δ) = max - exp(-δ²/(2σ²))·(max - min) + min: f(0) = 2·min, rising to max + min far
    away (far means more delay or attenuation). Delay: (int) round(f), clamped at 0.
    Attenuation: f clamped at 0. A_max is IQR's running maximum of every computed f,
    starting at 0 (before clamping). IQR never resets it between re-expansions of the same
    connection; here it is computed per expansion, which is the same value unless random
    arborizations change the farthest distance between runs.
    """

    class Params(BaseParams):
        """Parameters of ``gaussian`` (either role)."""

        min: float = Field(0.0, ge=-1000.0, le=1000.0)
        max: float = Field(1.0, ge=-1000.0, le=1000.0)
        sigma: float = Field(0.5, ge=0.0, le=10.0)

    class DelayParams(_MinMaxDelay):
        """``gaussian`` as a delay."""

        sigma: float = Field(0.5, ge=0.0, le=10.0)

    AttenuationParams = Params

    @staticmethod
    def evaluate(p: Any, dist: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return max - exp(-δ²/2σ²)·(max - min) + min."""
        s = float(p.sigma) if p.sigma != 0 else 1e-4
        lo, hi = float(p.min), float(p.max)
        # IQR's operation order: fMax - exp(-(d*d)/(2*s*s)) * (fMax - fMin) + fMin.
        return hi - np.exp(-((dist * dist) / (2 * s * s))) * (hi - lo) + lo

    @staticmethod
    def to_delay(p: Any, f: np.ndarray) -> np.ndarray:
        """Round half away from zero, clamp at 0."""
        return np.maximum(round_half_away(f), 0).astype(np.int64)

    @staticmethod
    def to_attenuation(p: Any, f: np.ndarray) -> np.ndarray:
        """Clamp at 0."""
        return np.where(f >= 0, f, 0.0)

    @staticmethod
    def a_max(p: Any, f: np.ndarray) -> float:
        """Return the running maximum of f, which starts at 0 (IQR's ``fMaxValue``)."""
        return float(max(0.0, f.max())) if f.size else 0.0


@FUNCTIONS.register("block")
class FunBlock(Function):
    """IQR ``FunBlock``: ``min`` within half the block width, ``max`` beyond.

    Parameters
    ----------
    min : default 0
        Delay: int in [0, 1000]. Attenuation: float in [0, 1000].
    max : default 1
        Same ranges.
    width : int in [0, 1000], default 1
        The block width; IQR's DTD also lists ``height``, which the code never reads.

    Notes
    -----
    f(δ) = min if δ <= width // 2 (integer division), else max. A_max = max(min, max).
    """

    class Params(_MinMax):
        """Parameters of ``block`` (either role)."""

        width: int = Field(1, ge=0, le=1000)

    class DelayParams(_MinMaxDelay):
        """``block`` as a delay."""

        width: int = Field(1, ge=0, le=1000)

    AttenuationParams = Params

    @staticmethod
    def evaluate(p: Any, dist: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return min inside the block, max outside."""
        return np.where(dist <= p.width // 2, float(p.min), float(p.max))

    @staticmethod
    def to_delay(p: Any, f: np.ndarray) -> np.ndarray:
        """Truncate (IQR: ``(int)fMin`` / ``(int)fMax``)."""
        return _trunc_int(f)

    @staticmethod
    def a_max(p: Any, f: np.ndarray) -> float:
        """Return max(min, max)."""
        return float(max(p.min, p.max))


@FUNCTIONS.register("random")
class FunRandom(Function):
    """IQR ``FunRandom``: uniform random values in [0, max], ignoring δ.

    Parameters
    ----------
    max : default 0
        Delay: int in [0, 1000]. Attenuation: float in [0, 1]. (IQR's DTD calls it
        ``probability``; the code reads ``max``.)

    Notes
    -----
    With R = (int)(max·10⁴), each synapse gets f = rint(U·R)/10⁴ (U uniform, one draw per
    synapse in synapse order), i.e. values quantised to 1e-4 whose end points are half as
    likely. Delay (int) round(f); attenuation f. A_max = 1.
    """

    Params, DelayParams, AttenuationParams = _one_value_models("max")

    @staticmethod
    def evaluate(p: Any, dist: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Return rint(U·R)/1e4 per synapse."""
        factor = 10000.0
        span = float(int(float(p.max) * factor))  # C (int) truncation of max·10⁴
        return np.rint(rng.random(dist.shape) * span) / factor
