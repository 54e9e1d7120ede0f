"""Plugin neuron types of the SyntheticAnt, for what IQR's standard types cannot express.

* ``synthant.accumulator``: a perfect integrator with a reset gate, the heading-direction
  accumulator (HDA) cell of docs/model.md §1.3 (Kubie & Fenton's accumulating head-direction cell).
* ``synthant.product``: multiplicative gain modulation, act = gain · E · Mod, the operation of
  the central-complex steering cells (CPU1 = CPU4 × TB1 in Stone et al. 2017) that turns a
  target-vector population and the compass into a turn command.

Each type's update is one compiled kernel (:func:`neurosim.plugin.jit`) over its state arrays,
element by element in the order of the numpy operations it replaces, so the bits are the same
with and without numba.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import Field

from neurosim.plugin import NEURONS, NeuronType, Real, Step, jit
from neurosim.plugin import Params as BaseParams


@jit
def accumulate(e: np.ndarray, i: np.ndarray, m: np.ndarray, a: np.ndarray, ge: float,
               gi: float, level: float) -> None:
    """One accumulator tick in place: reset where m >= level, then a <- a + ge·e − gi·i.

    ``ge·e`` and ``gi·i`` are written back to ``e`` and ``i`` (as the numpy update did); a
    gain of 1 is skipped, which changes no bit.
    """
    for j in range(a.shape[0]):
        if m[j] >= level:
            a[j] = 0.0
        x = e[j]
        if ge != 1.0:
            x = x * ge
            e[j] = x
        y = i[j]
        if gi != 1.0:
            y = y * gi
            i[j] = y
        a[j] = a[j] + x - y


@jit
def product(e: np.ndarray, i: np.ndarray, m: np.ndarray, v: np.ndarray, a: np.ndarray,
            gain: float, th: float) -> None:
    """One product tick in place: v <- gain·(e − i)·m, a <- v where v >= th, else 0."""
    for j in range(a.shape[0]):
        x = (e[j] - i[j]) * m[j]
        if gain != 1.0:
            x = x * gain
        v[j] = x
        a[j] = x if x >= th else 0.0


@NEURONS.register("synthant.accumulator")
class Accumulator(NeuronType):
    r"""Accumulator with reset: the HDA cell.

    Notes
    -----
    Per cell i and tick t::

        v_i(t) = [Mod_i(t) < reset_level]·v_i(t−1) + exc_gain·E_i(t) − inh_gain·I_i(t)
        a_i(t) = v_i(t)

    A modulatory input at or above ``reset_level`` empties the cell (the input of that same tick
    is still added, so no step is lost). Fed with ``odometry_code`` = Δs·(1 + cos(θ_c − φ_j))/2
    and ``exc_gain: 2``, a population of N cells holds a_j = L + Σ Δs·cos(θ_c − φ_j), L the path
    length since the reset, and decodes to the displacement with (2/N)·Σ_j a_j·u_j (the L term
    cancels because Σ_j u_j = 0).
    """

    class Params(BaseParams):
        """Parameters of ``synthant.accumulator``."""

        exc_gain: Real = Field(1.0, description="gain of the excitatory (integrated) input")
        inh_gain: Real = Field(1.0, description="gain of the inhibitory input")
        reset_level: Real = Field(0.5, description="Mod at or above this empties the cell")

    states: ClassVar[tuple[str, ...]] = ("act",)
    feedback: ClassVar[tuple[str, ...]] = ("act",)

    @staticmethod
    def make_step(p: BaseParams, s: dict[str, np.ndarray], rng: np.random.Generator) -> Step:
        """Bind the state arrays and return the in-place update."""
        assert isinstance(p, Accumulator.Params)  # the build validated p with this model
        e, i, m, a = s["exc_in"], s["inh_in"], s["mod_in"], s["act"]
        ge, gi, level = float(p.exc_gain), float(p.inh_gain), float(p.reset_level)

        def step() -> None:
            accumulate(e, i, m, a, ge, gi, level)

        return step


@NEURONS.register("synthant.product")
class Product(NeuronType):
    r"""Multiplicative gain field: the excitatory input gated by the modulatory input.

    Notes
    -----
    Per cell i and tick t::

        v_i(t) = gain·(E_i(t) − I_i(t))·Mod_i(t)
        a_i(t) = v_i(t) if v_i(t) ≥ threshold, else 0

    With a target population t_j on E and the compass population shifted by a quarter turn on
    Mod, Σ_j a_j ∝ sin(φ_target − θ): the left-turn drive of the steering
    primitive (docs/model.md §1.2).
    """

    class Params(BaseParams):
        """Parameters of ``synthant.product``."""

        gain: Real = Field(1.0, description="scale of the product")
        threshold: Real = Field(-1e300, description="outputs below this are silenced")

    states: ClassVar[tuple[str, ...]] = ("vm", "act")
    feedback: ClassVar[tuple[str, ...]] = ("act",)

    @staticmethod
    def make_step(p: BaseParams, s: dict[str, np.ndarray], rng: np.random.Generator) -> Step:
        """Bind the state arrays and return the in-place update."""
        assert isinstance(p, Product.Params)  # the build validated p with this model
        e, i, m, v, a = s["exc_in"], s["inh_in"], s["mod_in"], s["vm"], s["act"]
        gain, th = float(p.gain), float(p.threshold)

        def step() -> None:
            product(e, i, m, v, a, gain, th)

        return step
