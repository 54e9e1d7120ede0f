"""The compiled backend: the tick's operations over the flat arrays, as numba kernels."""

from .jit import HAVE_NUMBA, jit

__all__ = ["HAVE_NUMBA", "jit"]
