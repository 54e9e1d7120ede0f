"""IQR's five standard neuron types (``StandardTypes/Neurons/*.cpp``), one class each.

Each class states its equations in its docstring and builds its vectorised step from the
helpers of :mod:`~neurosim.types.neurons.shared`; the classes register themselves on import.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import Field

from ...errors import SimulationError
from ..base import NeuronType, Real, Step
from ..base import Params as BaseParams
from ..registry import NEURONS
from .shared import (
    THRESHOLD_DESCRIPTION,
    FiringParams,
    MembraneParams,
    bind,
    check_clip,
    make_integrate,
    make_mask,
)

__all__ = [
    "IntegrateFire",
    "LinearThreshold",
    "PyramidalApicalShunt",
    "RandomSpike",
    "Sigmoid",
]


@NEURONS.register("linear_threshold")
class LinearThreshold(NeuronType):
    r"""Linear threshold neuron (IQR ``neuronLinearThreshold``, docs/iqr.md §2.1).

    The output is graded and equals the membrane potential when it reaches the threshold.

    Notes
    -----
    Per cell i and tick t, with m_i ~ Bernoulli(probability) drawn per cell per tick::

        v_i(t) = persistence·v_i(t−1) + exc_gain·E_i(t) − inh_gain·I_i(t)
        if clip: v_i(t) ← min(max(v_i(t), vm_min), vm_max)
        a_i(t) = m_i·v_i(t)  if v_i(t) ≥ threshold,  else 0

    With the defaults (gains 1, persistence 0, threshold 0, P = 1) the type is a rectifying
    pass-through, a = max(E − I, 0): negative potentials are silenced. ``exc_in`` and ``inh_in``
    hold the gained inputs after the step.
    """

    class Params(FiringParams):
        """Parameters of ``linear_threshold`` (IQR defaults)."""

    states: ClassVar[tuple[str, ...]] = ("vm", "act")
    feedback: ClassVar[tuple[str, ...]] = ("act", "vm")
    uses_rng: ClassVar[bool] = True

    @staticmethod
    def make_step(p: BaseParams, s: dict[str, np.ndarray], rng: np.random.Generator) -> Step:
        """Return ``step()``, updating ``exc_in``, ``inh_in``, ``vm`` and ``act`` in place.

        See :meth:`NeuronType.make_step`.
        """
        assert isinstance(p, LinearThreshold.Params)
        e, i, v, a = bind(s, ("exc_in", "inh_in", "vm", "act"))
        integrate = make_integrate(p, e, i, v)
        mask = make_mask(p.probability, rng, v.shape[0])
        th = p.threshold
        fire = np.empty(v.shape[0], dtype=bool)

        def step() -> None:
            integrate()
            np.greater_equal(v, th, out=fire)
            if mask is not None:
                mask(fire)
            # copyto(where=) instead of v*fire: silenced cells get +0.0, not -0.0 or NaN·0.
            a.fill(0.0)
            np.copyto(a, v, where=fire)

        return step

    @classmethod
    def check(cls, p: BaseParams) -> str | None:
        """Return a message when clip is on and vm_min > vm_max, else None."""
        return check_clip(p)


@NEURONS.register("integrate_fire")
class IntegrateFire(NeuronType):
    r"""Integrate & fire neuron (IQR ``neuronIntegrateFire``, docs/iqr.md §2.2).

    Notes
    -----
    Steps 1–2 are those of :class:`LinearThreshold` (gains, persistence, optional clip); then,
    with m_i ~ Bernoulli(probability)::

        s_i(t) = m_i·[v_i(t) ≥ threshold]                      (the spike, 0 or 1)

    IQR code behaviour (``documented_spike = False``, the default)::

        a_i(t) = s_i(t)                                         (height 1, spkAmpl ignored)
        if spike_amplitude ≠ 0: v_i ← v_i − reset·a_i(t)/spike_amplitude

    Documented behaviour (``documented_spike = True``, the IQR manual)::

        a_i(t) = spike_amplitude·s_i(t)
        v_i ← v_i − reset·s_i(t)

    The reset is subtractive and comes after the clip, so v may lie below vm_min until the
    next tick's clip. In the code behaviour spike_amplitude = 0 disables the reset (IQR's
    guard against dividing by zero), which is reproduced.
    """

    class Params(FiringParams):
        """Parameters of ``integrate_fire`` (IQR defaults)."""

        spike_amplitude: Real = Field(
            1.0, description="spkAmpl: spike height (documented) / reset divisor (IQR code)"
        )
        reset: Real = Field(0.0, description="vmReset: subtracted from v after a spike")
        documented_spike: bool = Field(
            False,
            description="use the manual's rule (spike = spike_amplitude, reset = vmReset) "
            "instead of IQR's code (spike = 1, reset = vmReset/spkAmpl)",
        )

    states: ClassVar[tuple[str, ...]] = ("vm", "act")
    feedback: ClassVar[tuple[str, ...]] = ("act", "vm")
    uses_rng: ClassVar[bool] = True

    @staticmethod
    def make_step(p: BaseParams, s: dict[str, np.ndarray], rng: np.random.Generator) -> Step:
        """Return ``step()``, updating ``exc_in``, ``inh_in``, ``vm`` and ``act`` in place.

        See :meth:`NeuronType.make_step`.
        """
        assert isinstance(p, IntegrateFire.Params)
        e, i, v, a = bind(s, ("exc_in", "inh_in", "vm", "act"))
        integrate = make_integrate(p, e, i, v)
        mask = make_mask(p.probability, rng, v.shape[0])
        th = p.threshold
        if p.documented_spike:
            height, drop = p.spike_amplitude, p.reset
        else:
            # IQR: act = 1 per spike and v -= vmReset·act/spkAmpl, skipped when spkAmpl == 0.
            # vmReset·1/spkAmpl is computed once here; (r·1)/A == r/A exactly in IEEE.
            height = 1.0
            drop = p.reset / p.spike_amplitude if p.spike_amplitude != 0.0 else 0.0
        fire = np.empty(v.shape[0], dtype=bool)

        def step() -> None:
            integrate()
            np.greater_equal(v, th, out=fire)
            if mask is not None:
                mask(fire)
            a.fill(0.0)
            np.copyto(a, height, where=fire)
            if drop != 0.0:
                np.subtract(v, drop, out=v, where=fire)

        return step

    @classmethod
    def check(cls, p: BaseParams) -> str | None:
        """Return a message when clip is on and vm_min > vm_max, else None."""
        return check_clip(p)


@NEURONS.register("random_spike")
class RandomSpike(NeuronType):
    r"""Random spike source (IQR ``neuronRandomSpike``, docs/iqr.md §2.3).

    Notes
    -----
    The type ignores all input; per cell and tick, with m_i ~ Bernoulli(probability)::

        a_i(t) = spike_amplitude·m_i(t)

    probability = 1 gives a constant output of spike_amplitude and draws nothing.
    """

    class Params(BaseParams):
        """Parameters of ``random_spike`` (IQR defaults)."""

        probability: Real = Field(0.3, ge=0, le=1, description="probability: chance of a spike")
        spike_amplitude: Real = Field(1.0, description="spkAmpl: height of a spike")

    states: ClassVar[tuple[str, ...]] = ("act",)
    feedback: ClassVar[tuple[str, ...]] = ("act",)
    uses_rng: ClassVar[bool] = True

    @staticmethod
    def make_step(p: BaseParams, s: dict[str, np.ndarray], rng: np.random.Generator) -> Step:
        """Return ``step()``, writing ``act`` in place (see :meth:`NeuronType.make_step`)."""
        assert isinstance(p, RandomSpike.Params)
        (a,) = bind(s, ("act",))
        amp = p.spike_amplitude
        mask = make_mask(p.probability, rng, a.shape[0])
        spike = np.empty(a.shape[0], dtype=bool)

        if mask is None:

            def refill() -> None:
                # Refilled every tick (not once at bind time) so a stimulus that clamped act
                # on an earlier tick does not persist.
                a.fill(amp)

            return refill

        def step() -> None:
            spike.fill(True)
            mask(spike)
            a.fill(0.0)
            np.copyto(a, amp, where=spike)

        return step


@NEURONS.register("sigmoid")
class Sigmoid(NeuronType):
    r"""Sigmoid neuron (IQR ``neuronSigmoid``, docs/iqr.md §2.4).

    Notes
    -----
    Per cell i and tick t::

        v_i(t) = persistence·v_i(t−1) + exc_gain·E_i(t) − inh_gain·I_i(t)
        if clip: v_i(t) ← min(max(v_i(t), vm_min), vm_max)
        a_i(t) = ½·(1 + tanh(2·slope·(v_i(t) − midpoint)))

    The output equals the logistic 1/(1 + exp(−4·slope·(v − midpoint))) and lies in (0, 1)
    (in floating point it may reach 0 or 1). IQR computes it with tanh, and so does this type.
    There is no probability and no threshold. IQR's history-depth-2 ``vm`` only serves to read
    v(t−1), which is what the in-place update uses.
    """

    class Params(MembraneParams):
        """Parameters of ``sigmoid`` (IQR defaults)."""

        midpoint: Real = Field(0.0, description="midpoint: v at which a = 1/2")
        slope: Real = Field(1.0, description="slope: da/dv at the midpoint")

    states: ClassVar[tuple[str, ...]] = ("vm", "act")
    feedback: ClassVar[tuple[str, ...]] = ("act", "vm")
    uses_rng: ClassVar[bool] = False

    @staticmethod
    def make_step(p: BaseParams, s: dict[str, np.ndarray], rng: np.random.Generator) -> Step:
        """Return ``step()``, updating ``exc_in``, ``inh_in``, ``vm`` and ``act`` in place.

        See :meth:`NeuronType.make_step`.
        """
        assert isinstance(p, Sigmoid.Params)
        e, i, v, a = bind(s, ("exc_in", "inh_in", "vm", "act"))
        integrate = make_integrate(p, e, i, v)
        mid, k = p.midpoint, 2.0 * p.slope

        def step() -> None:
            integrate()
            # a is used as the scratch buffer: ½·(1 + tanh(k·(v − mid))), all in place.
            np.subtract(v, mid, out=a)
            np.multiply(a, k, out=a)
            np.tanh(a, out=a)
            np.add(a, 1.0, out=a)
            np.multiply(a, 0.5, out=a)

        return step

    @classmethod
    def check(cls, p: BaseParams) -> str | None:
        """Return a message when clip is on and vm_min > vm_max, else None."""
        return check_clip(p)


@NEURONS.register("pyramidal_apical_shunt")
class PyramidalApicalShunt(NeuronType):
    r"""Pyramidal cell with apical shunt (IQR ``neuronPyramidApicalShunt``, docs/iqr.md §2.5).

    Meant to be paired with the ``apical_shunt`` synapse, whose feedback reads ``shunt``.

    Notes
    -----
    Per cell i and tick t (no gains, no clip, no probability)::

        v_i(t)        = persistence·v_i(t−1) + E_i(t) − I_i(t)
        a_i(t)        = [v_i(t) ≥ threshold]            (deterministic binary spike)
        v_i(t)        ← v_i(t) − reset·a_i(t)
        backprop_i(t) = a_i(t−1)
        shunt_i(t)    = 1/(1 − Mod_i(t))

    IQR divides by zero when Mod = 1; here that raises :class:`~neurosim.errors.SimulationError`
    before any state of the tick is changed. Mod > 1 gives a negative shunt, as in IQR.
    """

    class Params(BaseParams):
        """Parameters of ``pyramidal_apical_shunt`` (IQR defaults)."""

        persistence: Real = Field(
            0.0, ge=0, le=1, description="vmPrs: fraction of the membrane potential kept per tick"
        )
        threshold: Real = Field(0.0, description=THRESHOLD_DESCRIPTION)
        reset: Real = Field(0.0, description="vmReset: subtracted from v after a spike")

    states: ClassVar[tuple[str, ...]] = ("vm", "act", "shunt", "backprop")
    feedback: ClassVar[tuple[str, ...]] = ("act", "vm", "shunt", "backprop")
    uses_rng: ClassVar[bool] = False

    @staticmethod
    def make_step(p: BaseParams, s: dict[str, np.ndarray], rng: np.random.Generator) -> Step:
        """Return ``step()``, updating ``vm``, ``act``, ``shunt`` and ``backprop`` in place.

        See :meth:`NeuronType.make_step` (``rng`` is unused: the type is deterministic).

        Raises
        ------
        SimulationError
            From ``step()``, when ``mod_in`` is exactly 1 in some cell.
        """
        assert isinstance(p, PyramidalApicalShunt.Params)
        e, i, m, v, a, shunt, bp = bind(
            s, ("exc_in", "inh_in", "mod_in", "vm", "act", "shunt", "backprop")
        )
        prs, th, drop = p.persistence, p.threshold, p.reset
        den = np.empty(v.shape[0])
        fire = np.empty(v.shape[0], dtype=bool)

        def step() -> None:
            # The guard runs first, so a failing tick leaves every state as it was; .all() is
            # one allocation-free reduction.
            np.subtract(1.0, m, out=den)
            if not den.all():
                cells = np.flatnonzero(den == 0.0).tolist()
                raise SimulationError(
                    "pyramidal_apical_shunt: state 'shunt' = 1/(1 - mod_in) is infinite: "
                    f"mod_in reached 1 in cell(s) {cells}"
                )
            np.copyto(bp, a)  # backprop(t) = a(t-1): copy before act is overwritten
            if prs != 1.0:
                np.multiply(v, prs, out=v)
            np.add(v, e, out=v)
            np.subtract(v, i, out=v)
            np.greater_equal(v, th, out=fire)
            np.copyto(a, fire)
            if drop != 0.0:
                np.subtract(v, drop, out=v, where=fire)
            np.divide(1.0, den, out=shunt)

        return step
