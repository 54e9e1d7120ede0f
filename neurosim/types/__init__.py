"""Registries and the built-in neuron, synapse, pattern, arborization and function types."""

from . import connectivity, functions, neurons, synapses  # noqa: F401  (register on import)
from .registry import ARBORIZATIONS, FUNCTIONS, MODULES, NEURONS, PATTERNS, SYNAPSES

__all__ = ["ARBORIZATIONS", "FUNCTIONS", "MODULES", "NEURONS", "PATTERNS", "SYNAPSES"]
