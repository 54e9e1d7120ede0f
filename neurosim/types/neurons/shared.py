"""What the built-in neuron types share: state binding, IQR's random mask and membrane.

The helpers run at ``make_step`` time only, never inside a step closure: they check and bind the
state arrays, and build the closures the types' steps call (:func:`make_mask`,
:func:`make_integrate`). The parameter models hold IQR's membrane parameters (gains,
persistence, clipping) and, for the firing types, the probability and threshold.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from pydantic import Field

from ..base import Params as BaseParams
from ..base import Real, Step, check_vectors

__all__ = [
    "THRESHOLD_DESCRIPTION",
    "FiringParams",
    "MembraneParams",
    "bind",
    "check_clip",
    "make_integrate",
    "make_mask",
]


# --------------------------------------------------------------------------------------------
# helpers used at make_step time only (never inside a step closure)
# --------------------------------------------------------------------------------------------

# Each make_step (and check) receives the parameters its own ``Params`` model validated, typed
# as the base model by the NeuronType signature; its first line, ``assert isinstance(p, ...)``,
# states that for the type checker (it runs once per group at build time, not per tick).


def bind(s: dict[str, np.ndarray], names: tuple[str, ...]) -> list[np.ndarray]:
    """Fetch the state arrays ``names`` from ``s``, checking they are (N,) float64 arrays.

    The step closures write with ``out=``; a wrong dtype or shape would silently cast or
    broadcast, so it is rejected here, once, instead.
    """
    check_vectors(((name, _state(s, name)) for name in names), "state", "cells")
    return [s[name] for name in names]


def _state(s: dict[str, np.ndarray], name: str) -> np.ndarray:
    try:
        return s[name]
    except KeyError:
        raise ValueError(f"state '{name}' is missing from the state arrays") from None


def make_mask(
    probability: float, rng: np.random.Generator, n: int
) -> Callable[[np.ndarray], None] | None:
    """Return ``mask(fire)`` that ANDs a fresh Bernoulli(P) draw into ``fire``, or None if P == 1.

    u is drawn as ``rng.random(N)`` (into a preallocated buffer, same stream) and
    m = [u ≥ 1 − P], IQR's rule. P = 0 gives all zeros (u < 1) without drawing: the outcome
    is certain, and a group's stream is its own, so skipping the draw changes nothing else.
    """
    if probability == 1.0:
        return None
    if probability == 0.0:
        return lambda fire: fire.fill(False)
    u = np.empty(n)
    keep = np.empty(n, dtype=bool)
    cut = 1.0 - probability
    draw = rng.random

    def mask(fire: np.ndarray) -> None:
        draw(out=u)
        np.greater_equal(u, cut, out=keep)
        np.logical_and(fire, keep, out=fire)

    return mask


def make_integrate(p: MembraneParams, e: np.ndarray, i: np.ndarray, v: np.ndarray) -> Step:
    """Return the membrane update shared by Linear threshold, I&F and Sigmoid (iqr.md §2.1 1–2).

    v ← persistence·v + exc_gain·E − inh_gain·I, then the optional clip. The gained inputs are
    written back into ``exc_in``/``inh_in`` (docs/iqr.md §2.0). The operations run in IQR's order,
    ((vmPrs·v) + gE·E) − gI·I, so results match IQR to the last bit.
    """
    ge, gi, prs = p.exc_gain, p.inh_gain, p.persistence
    clip, lo, hi = p.clip, p.vm_min, p.vm_max

    def integrate() -> None:
        # Multiplications by 1 are skipped: they are exact no-ops and cost a ufunc call each.
        if ge != 1.0:
            np.multiply(e, ge, out=e)
        if gi != 1.0:
            np.multiply(i, gi, out=i)
        if prs != 1.0:
            np.multiply(v, prs, out=v)
        np.add(v, e, out=v)
        np.subtract(v, i, out=v)
        if clip:  # maximum/minimum: the same values as np.clip at a third of its call cost
            np.maximum(v, lo, out=v)
            np.minimum(v, hi, out=v)

    return integrate


def check_clip(p: BaseParams) -> str | None:
    """Return the message of the membrane types' ``check``: clip on with vm_min > vm_max."""
    assert isinstance(p, MembraneParams)  # called by the membrane types' check only
    if p.clip and p.vm_min > p.vm_max:
        return f"clip is on but vm_min ({p.vm_min}) > vm_max ({p.vm_max})"
    return None


# --------------------------------------------------------------------------------------------
# parameter models
# --------------------------------------------------------------------------------------------


class MembraneParams(BaseParams):
    """Gains, persistence and clipping: the membrane part of IQR's Linear threshold (§2.1)."""

    exc_gain: Real = Field(1.0, ge=0, description="excGain: gain g_E of the excitatory input")
    inh_gain: Real = Field(1.0, ge=0, description="inhGain: gain g_I of the inhibitory input")
    persistence: Real = Field(
        0.0, ge=0, le=1, description="vmPrs: fraction of the membrane potential kept per tick"
    )
    clip: bool = Field(False, description="clipVm: clip v to [vm_min, vm_max] after integration")
    vm_min: Real = Field(0.0, description="vmMin: lower clip bound (used only when clip is on)")
    vm_max: Real = Field(1.0, description="vmMax: upper clip bound (used only when clip is on)")


#: the description of every type's ``threshold`` parameter
THRESHOLD_DESCRIPTION = "threshold: a cell is active when v >= threshold"


class FiringParams(MembraneParams):
    """The membrane plus IQR's probability mask and threshold (Linear threshold, I&F)."""

    probability: Real = Field(
        1.0, ge=0, le=1,
        description="probability: chance P that a cell's output is let through each tick",
    )
    threshold: Real = Field(0.0, description=THRESHOLD_DESCRIPTION)
