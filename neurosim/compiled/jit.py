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
#: numba's parallel range in a :func:`jit` kernel compiled with ``parallel=True``, else range
prange = numba.prange if numba is not None else range


def jit(fn: F | None = None, *, parallel: bool = False, reassociate: bool = False) -> Any:
    """Return ``fn`` compiled by numba (nopython, cached on disk), or ``fn`` itself.

    ``parallel=True`` (as ``@jit(parallel=True)``) runs its :data:`prange` loops on numba's
    threads (:func:`set_threads`); such a kernel compiles in every process (numba's cache of
    parallel code has known faults: numba/numba#7522, #8578), and must be called from
    Python, not from another kernel. ``reassociate=True`` lets the compiler reorder additions
    (so it can vectorise a sum), keeping NaN and inf: only for a sum whose rounding does not
    matter, such as a test for finiteness.
    """
    def wrap(f: F) -> F:
        if numba is None:
            return f
        return cast(F, numba.njit(cache=not parallel, nogil=True, error_model="numpy",
                                  parallel=parallel,
                                  fastmath={"reassoc"} if reassociate else False)(f))

    return wrap if fn is None else wrap(fn)


def set_threads(n: int) -> int:
    """Use ``n`` threads in parallel kernels (at most numba's pool size); return how many."""
    if numba is None:
        return 1
    n = max(1, min(n, numba.config.NUMBA_NUM_THREADS))
    numba.set_num_threads(n)
    return n
