"""``jit``: compile a function with numba when numba imports, else return it unchanged.

numba is optional (the ``compiled`` extra, which ``make run`` and ``make test`` install). Code
written for :func:`jit` is plain Python over numpy arrays and ``math`` functions, so without
numba it still runs, unchanged and slower. The options are the ones every kernel here needs:

* ``cache=True``: the machine code is kept on disk next to the source (``__pycache__``), so
  a kernel compiles once per machine, not once per process;
* ``error_model="numpy"``: a division by zero gives inf or NaN, as numpy does, instead of
  raising ZeroDivisionError, so the compiled and the numpy path agree;
* no ``fastmath``: IEEE arithmetic in the order written (no reassociation, no fused
  multiply-add), so results are bit-identical to the same operations done by numpy, whose
  ``sin``, ``cos``, ``exp``, ``atan2``, ``sqrt`` are the C library's, as numba's are. (numpy's
  float64 ``tanh`` is its own SIMD code and differs from the C library's in the last bit.)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

F = TypeVar("F", bound=Callable[..., Any])

numba: Any
try:
    import numba
except ImportError:  # the numpy path and the uncompiled kernels are used
    numba = None

HAVE_NUMBA = numba is not None


def jit(fn: F) -> F:
    """Return ``fn`` compiled by numba (nopython, cached on disk), or ``fn`` itself."""
    if numba is None:
        return fn
    return cast(F, numba.njit(cache=True, nogil=True, error_model="numpy")(fn))
