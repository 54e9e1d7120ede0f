"""Built-in neuron types: IQR's five standard neurons, equation for equation.

Every type reproduces the update of the IQR source (``StandardTypes/Neurons/*.cpp``, summarised
in ``docs/iqr.md`` §2 and §11.1) as a vectorised step over all cells of a group. The group
operation writes the raw summed inputs E, I and Mod into the states ``exc_in``, ``inh_in`` and
``mod_in`` before each call (docs/iqr.md §2.0); types with gains then overwrite ``exc_in`` and
``inh_in`` with the gained values, as IQR does, so that recorded inputs show the gain.

Random masks follow IQR's ``fillProbabilityMask``: m_i = [u_i ≥ 1 − P] with u = ``rng.random(N)``
drawn once per tick, so m_i ~ Bernoulli(P). A type draws only while P < 1, so deterministic
groups (P = 1, the default) never consume random numbers.

Parameter models keep IQR's defaults and enforce only the ranges IQR's equations need
(probabilities and persistence in [0, 1], gains ≥ 0, finite numbers). IQR's GUI ranges
(threshold ∈ [0, 1], vm_max ≤ 1, ...) were never enforced on load and are not enforced here.

The types are in :mod:`~neurosim.types.neurons.standard` (one class each, its equations in its
docstring); the helpers and parameter models they share are in
:mod:`~neurosim.types.neurons.shared`.
"""

from .standard import IntegrateFire, LinearThreshold, PyramidalApicalShunt, RandomSpike, Sigmoid

__all__ = [
    "IntegrateFire",
    "LinearThreshold",
    "PyramidalApicalShunt",
    "RandomSpike",
    "Sigmoid",
]
