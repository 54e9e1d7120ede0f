"""The SyntheticAnt's compiled kernels give the bits of their uncompiled source (``py_func``),
so a machine without numba runs the same model; and the per-tick path they serve is bit for bit
the numpy code it replaced."""

import numpy as np
import pytest
from synthant.memory.distances import distances
from synthant.neurons import accumulate, product

from neurosim.plugin import HAVE_NUMBA

compiled = pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")


def _values(rng: np.random.Generator, n: int) -> np.ndarray:
    """Values over many magnitudes, with exact zeros, ones and negative zeros among them."""
    x = rng.normal(size=n) * 10.0 ** rng.integers(-6, 6, size=n)
    x[rng.random(n) < 0.1] = 0.0
    x[rng.random(n) < 0.05] = -0.0
    x[rng.random(n) < 0.05] = 1.0
    return x


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()


@compiled
def test_distances_kernel_is_its_source():
    rng = np.random.default_rng(0)
    for k in (0, 1, 3, 8, 24):
        pts = _values(rng, 2 * k).reshape(k, 2)
        for x, y in _values(rng, 20).reshape(10, 2):
            got, want = np.zeros(k), np.zeros(k)
            distances(float(x), float(y), pts, got)
            distances.py_func(float(x), float(y), pts, want)
            assert _same(got, want)


def test_distances_are_np_hypot_of_the_differences():
    # the numpy expression the missing check used: np.hypot(*(position - p_exp)) per landmark
    rng = np.random.default_rng(1)
    pts = _values(rng, 200).reshape(100, 2)
    pos = _values(rng, 2)
    got = np.zeros(100)
    distances(float(pos[0]), float(pos[1]), pts, got)
    want = np.array([float(np.hypot(*(pos - p))) for p in pts])
    assert _same(got, want)


def _accumulator_numpy(e, i, m, a, ge, gi, level):
    """The numpy update synthant.accumulator had before its kernel."""
    a[m >= level] = 0.0
    if ge != 1.0:
        np.multiply(e, ge, out=e)
    if gi != 1.0:
        np.multiply(i, gi, out=i)
    np.add(a, e, out=a)
    np.subtract(a, i, out=a)


def _product_numpy(e, i, m, v, a, gain, th):
    """The numpy update synthant.product had before its kernel."""
    np.subtract(e, i, out=v)
    np.multiply(v, m, out=v)
    if gain != 1.0:
        np.multiply(v, gain, out=v)
    fire = v >= th
    a.fill(0.0)
    np.copyto(a, v, where=fire)


@pytest.mark.parametrize("ge, gi, level", [(1.0, 1.0, 0.5), (2.0, 1.0, 0.5), (0.3, 1.7, -1.0)])
def test_accumulate_kernel_is_its_source_and_the_numpy_update(ge, gi, level):
    rng = np.random.default_rng(2)
    n = 37
    state = [_values(rng, n) for _ in range(4)]  # e, i, m, a
    state[2][::5] = level  # the reset's boundary
    runs = {}
    for name, fn in (("kernel", accumulate), ("source", getattr(accumulate, "py_func", None)),
                     ("numpy", _accumulator_numpy)):
        if fn is None:
            continue
        s = [x.copy() for x in state]
        fn(*s, ge, gi, level)
        runs[name] = s
    for s in runs.values():
        assert all(_same(x, y) for x, y in zip(s, runs["numpy"], strict=True))


@pytest.mark.parametrize("gain, th", [(1.0, -1e300), (2.5, 0.0), (-0.7, 0.1)])
def test_product_kernel_is_its_source_and_the_numpy_update(gain, th):
    rng = np.random.default_rng(3)
    n = 41
    state = [_values(rng, n) for _ in range(5)]  # e, i, m, v, a
    runs = {}
    for name, fn in (("kernel", product), ("source", getattr(product, "py_func", None)),
                     ("numpy", _product_numpy)):
        if fn is None:
            continue
        s = [x.copy() for x in state]
        fn(*s, gain, th)
        runs[name] = s
    for s in runs.values():
        assert all(_same(x, y) for x, y in zip(s, runs["numpy"], strict=True))
