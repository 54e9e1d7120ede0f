"""Built-in synapse types: IQR's Fixed weight, Hebbian and Apical shunt (docs/iqr.md §3, §11.2).

A synapse type computes the output o_s of every synapse s of a connection from x_s, the
pre-synaptic ``act`` of this tick, and y_s, the bound post-synaptic feedback state read at the
synapse's delay. Attenuation, delay and summation onto the post cells belong to the connection
operation (docs/iqr.md §3.1 steps 5–7), not to the type.

``make_step(p, x, y, s, out)`` binds the arrays once; the connection operation refills ``x`` and
``y[...]`` in place before each call, and the closure writes ``out`` and updates the per-synapse
states in place.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import Field, model_validator

from .base import Params as BaseParams
from .base import Real, Step, SynapseType, check_vectors
from .registry import SYNAPSES

__all__ = ["ApicalShunt", "FixedWeight", "Hebbian"]


def _check_arrays(**arrays: np.ndarray) -> int:
    """Check that all per-synapse arrays are 1-D float64 of one length; return that length."""
    return check_vectors(arrays.items(), "synapse array", "entries")


def _feedback(y: dict[str, np.ndarray], name: str) -> np.ndarray:
    try:
        return y[name]
    except KeyError:
        raise ValueError(f"feedback input '{name}' is not bound") from None


def _weight(s: dict[str, np.ndarray]) -> np.ndarray:
    try:
        return s["weight"]
    except KeyError:
        raise ValueError("synapse state 'weight' is missing") from None


@SYNAPSES.register("fixed")
class FixedWeight(SynapseType):
    r"""Fixed-weight synapse (IQR ``synapseFixedWeight`` / ``synapseUniformFixedWeight``, §3.2).

    Notes
    -----
    Per synapse s::

        o_s(t) = w_s·x_s(t)

    IQR has one scalar ``weight`` per connection; here it is the initial value of the
    per-synapse state ``weight``, which explicit ``weights:`` may replace. The type is
    ``linear``, so the builder compiles it into sparse matrices; :meth:`make_step` is the
    slow reference path.
    """

    class Params(BaseParams):
        """Parameters of ``fixed`` (IQR default; IQR's GUI range [-1, 1] is not enforced)."""

        weight: Real = Field(1.0, description="weight: the connection's scalar weight")

    states: ClassVar[tuple[str, ...]] = ("weight",)
    feedback: ClassVar[dict[str, str]] = {}
    linear: ClassVar[bool] = True

    @staticmethod
    def initial_weight(p: BaseParams) -> float:
        """Return ``p.weight``, the weight of every synapse without explicit ``weights:``."""
        assert isinstance(p, FixedWeight.Params)
        return p.weight

    @staticmethod
    def make_step(
        p: BaseParams,
        x: np.ndarray,
        y: dict[str, np.ndarray],
        s: dict[str, np.ndarray],
        out: np.ndarray,
    ) -> Step:
        """Return ``step()``: ``out = weight·x`` (the slow reference path; see the notes).

        See :meth:`SynapseType.make_step`.
        """
        w = _weight(s)
        _check_arrays(x=x, weight=w, out=out)

        def step() -> None:
            np.multiply(w, x, out=out)

        return step


@SYNAPSES.register("hebbian")
class Hebbian(SynapseType):
    r"""Hebbian synapse (IQR ``synapseHebbian``, docs/iqr.md §3.4), with optional decay and bounds.

    Notes
    -----
    Per synapse s, with x_s the pre-synaptic ``act`` of this tick and y_s the feedback
    ``postact`` (by default the post cell's ``act``, read d_s ticks back)::

        w_s(t) = w_s(t−1) + learning_rate·y_s(t)·x_s(t) − decay·w_s(t−1)·y_s(t)
        w_s(t) ← min(max(w_s(t), w_min), w_max)          (only the bounds that are set)
        o_s(t) = w_s(t)·x_s(t)

    With the defaults (decay 0, no bounds, w_init 0) this is exactly IQR's code: weights start
    at 0, are unbounded and never decay. IQR declares ``decay`` but ignores it; decay > 0 uses
    the rule of IQR's documentation, Δw = η·y·x − ε·w·y. The output uses the updated weight.
    """

    class Params(BaseParams):
        """Parameters of ``hebbian``: IQR's ``lrate`` plus decay, bounds and initial weight."""

        learning_rate: Real = Field(0.1, ge=0, description="lrate: learning rate η")
        decay: Real = Field(
            0.0, ge=0, description="decay ε of the documented rule (0 = IQR code behaviour)"
        )
        w_min: Real | None = Field(None, description="lower weight bound (None = unbounded)")
        w_max: Real | None = Field(None, description="upper weight bound (None = unbounded)")
        w_init: Real = Field(0.0, description="initial weight of every synapse (IQR: 0)")

        @model_validator(mode="after")
        def _bounds_consistent(self) -> Hebbian.Params:
            # the cross-field rule on the bounds, checked when the parameters are validated
            lo, hi = self.w_min, self.w_max
            if lo is not None and hi is not None and lo > hi:
                raise ValueError(f"w_min ({lo}) > w_max ({hi})")
            # w_init outside the bounds is allowed: the clip after the first update applies
            # the bounds, exactly as for explicit ``weights:`` that lie outside them.
            return self

    states: ClassVar[tuple[str, ...]] = ("weight",)
    feedback: ClassVar[dict[str, str]] = {"postact": "act"}
    linear: ClassVar[bool] = False

    @staticmethod
    def initial_weight(p: BaseParams) -> float:
        """Return ``p.w_init`` (IQR starts every Hebbian weight at 0)."""
        assert isinstance(p, Hebbian.Params)
        return p.w_init

    @staticmethod
    def make_step(
        p: BaseParams,
        x: np.ndarray,
        y: dict[str, np.ndarray],
        s: dict[str, np.ndarray],
        out: np.ndarray,
    ) -> Step:
        """Return ``step()``: the learning rule on ``s["weight"]``, then ``out = weight·x``.

        See :meth:`SynapseType.make_step`.
        """
        assert isinstance(p, Hebbian.Params)
        w = _weight(s)
        post = _feedback(y, "postact")
        n = _check_arrays(x=x, postact=post, weight=w, out=out)
        lr, decay, lo, hi = p.learning_rate, p.decay, p.w_min, p.w_max
        dw = np.empty(n)
        loss = np.empty(n) if decay != 0.0 else dw

        def step() -> None:
            # (lrate·y)·x, IQR's order of operations, so default runs match IQR bit for bit.
            np.multiply(post, lr, out=dw)
            np.multiply(dw, x, out=dw)
            if decay != 0.0:
                np.multiply(w, decay, out=loss)
                np.multiply(loss, post, out=loss)
                np.subtract(dw, loss, out=dw)
            np.add(w, dw, out=w)
            if lo is not None:
                np.maximum(w, lo, out=w)
            if hi is not None:
                np.minimum(w, hi, out=w)
            np.multiply(w, x, out=out)

        return step


@SYNAPSES.register("apical_shunt")
class ApicalShunt(SynapseType):
    r"""Apical shunt synapse (IQR ``synapseApicalShunt``, docs/iqr.md §3.5).

    Notes
    -----
    Per synapse s, with y_s the feedback ``apical_shunt`` (by default the post cell's
    ``shunt`` = 1/(1 − Mod) of a ``pyramidal_apical_shunt`` group, read d_s ticks back)::

        o_s(t) = x_s(t)·y_s(t)

    The type has no parameters and no weight. IQR's unused ``apicalFeedback`` input is
    dropped.
    """

    class Params(BaseParams):
        """``apical_shunt`` has no parameters."""

    states: ClassVar[tuple[str, ...]] = ()
    feedback: ClassVar[dict[str, str]] = {"apical_shunt": "shunt"}
    linear: ClassVar[bool] = False

    @staticmethod
    def make_step(
        p: BaseParams,
        x: np.ndarray,
        y: dict[str, np.ndarray],
        s: dict[str, np.ndarray],
        out: np.ndarray,
    ) -> Step:
        """Return ``step()``: ``out = x·apical_shunt``.

        See :meth:`SynapseType.make_step`.
        """
        shunt = _feedback(y, "apical_shunt")
        _check_arrays(x=x, apical_shunt=shunt, out=out)

        def step() -> None:
            np.multiply(x, shunt, out=out)

        return step
