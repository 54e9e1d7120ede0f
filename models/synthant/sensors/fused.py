"""Two-term dot products rounded exactly as numpy's ``matmul`` rounds them here.

The numpy sensors rotate rays and project landmark and edge offsets on them with ``@`` over a
2-long inner axis, and numpy hands those products to BLAS. OpenBLAS's matrix-matrix kernels on
FMA hardware compute ``a0 b0 + a1 b1`` as one fused multiply-add, ``fma(a1, b1, a0 b0)`` (one
rounding less than ``a0 b0 + a1 b1``), while its matrix-vector path (a ``(1, 2)`` left operand)
does not fuse. The compiled sensors must round the same way to give the same bits, so
:func:`dot2` takes a flag saying which, and :data:`GEMM_FUSES` and :data:`GEMV_FUSES` say what
this numpy does, probed once at import on operands where the two roundings differ.

:func:`fma` is the correctly rounded ``a b + c``: LLVM's ``llvm.fma`` in compiled code; in
Python ``math.fma`` where it exists (3.13), else the exact rational sum rounded once (slow; the
uncompiled kernels only run in tests and without numba, where the arena uses numpy instead).
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np

from neurosim.plugin import HAVE_NUMBA, jit


def fma(a: float, b: float, c: float) -> float:
    """Return ``a * b + c`` rounded once (a fused multiply-add)."""
    if hasattr(math, "fma"):
        return float(math.fma(a, b, c))
    if math.isfinite(a) and math.isfinite(b):
        if not math.isfinite(c):
            return c  # inf or nan plus any finite product
        try:
            return float(Fraction(a) * Fraction(b) + Fraction(c))
        except OverflowError:
            return math.copysign(math.inf, a * b)
    return a * b + c  # an infinite or nan factor: no rounding to care about


if HAVE_NUMBA:
    from llvmlite import ir  # type: ignore[import-untyped]
    from numba.core import types
    from numba.extending import intrinsic, overload

    def _fma_intrinsic(typingctx, a, b, c):
        sig = types.float64(types.float64, types.float64, types.float64)

        def codegen(context, builder, signature, args):
            d = ir.DoubleType()
            fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
            return builder.call(fn, args)

        return sig, codegen

    _llvm_fma: Any = intrinsic(_fma_intrinsic)

    @overload(fma)
    def _fma_compiled(a, b, c):
        def impl(a, b, c):
            return _llvm_fma(float(a), float(b), float(c))

        return impl


@jit
def dot2(a0: float, b0: float, a1: float, b1: float, fused: bool) -> float:
    """``a0 b0 + a1 b1``, as one fused multiply-add ``fma(a1, b1, a0 b0)`` if ``fused``."""
    if fused:
        return fma(a1, b1, a0 * b0)
    return a0 * b0 + a1 * b1


def _fuses(rows: int) -> bool:
    # a0 b0 = -1 and a1 b1 = 1 - 2^-60 exactly: unfused, a1 b1 rounds to 1 and the sum is 0
    e = 2.0 ** -30
    a = np.zeros((rows, 2))
    a[:, 0] = -1.0
    a[:, 1] = 1.0 + e
    b = np.array([[1.0] * 4, [1.0 - e] * 4])
    return bool((a @ b)[0, 0] != 0.0)


#: whether numpy's ``(M, 2) @ (2, N)`` fuses, for ``M >= 2`` (matrix-matrix) ...
GEMM_FUSES = _fuses(2)
#: ... and for ``M == 1`` (matrix-vector)
GEMV_FUSES = _fuses(1)
