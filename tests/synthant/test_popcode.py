"""Population codes (synthant.popcode): closed forms and round-trip invariants."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from synthant import popcode as P

R2 = math.sqrt(0.5)
angles = st.floats(-20.0, 20.0, allow_nan=False)
rings = st.integers(3, 36)
coords = st.floats(-5.0, 5.0, allow_nan=False)


def wrapped(a: float) -> float:
    return math.remainder(a, 2.0 * math.pi)


# --------------------------------------------------------------------------- closed forms


def test_ring_geometry():
    np.testing.assert_allclose(P.preferred_angles(4), [0, math.pi / 2, math.pi, 3 * math.pi / 2])
    np.testing.assert_allclose(P.directions(4), [[1, 0], [0, 1], [-1, 0], [0, -1]], atol=1e-15)
    with pytest.raises(ValueError):
        P.directions(8)[0, 0] = 2.0  # shared by every caller, so read-only


def test_angle_code_closed_form():
    code = P.angle_code(0.0, 8)
    np.testing.assert_allclose(code, [1, (1 + R2) / 2, 0.5, (1 - R2) / 2, 0,
                                      (1 - R2) / 2, 0.5, (1 + R2) / 2], atol=1e-15)
    out = np.full(8, np.nan)
    assert P.angle_code(math.pi / 2, 8, out=out) is out
    np.testing.assert_allclose(out[[0, 2, 4, 6]], [0.5, 1.0, 0.5, 0.0], atol=1e-15)


def test_vector_code_closed_form():
    np.testing.assert_allclose(P.vector_code((2.0, 0.0), 4), [2, 0, -2, 0], atol=1e-15)
    np.testing.assert_allclose(P.vector_code((0.0, 1.0), 4), [0, 1, 0, -1], atol=1e-15)
    np.testing.assert_allclose(P.vector_code((1.0, 1.0), 8)[[0, 1, 2, 5]],
                               [1, math.sqrt(2), 1, -math.sqrt(2)], atol=1e-15)
    # one cell on: (2/n) u_j
    np.testing.assert_allclose(P.decode_vector([0, 1.0, 0, 0]), [0, 0.5], atol=1e-15)
    np.testing.assert_allclose(P.decode_vector(np.eye(4)), 0.5 * P.directions(4), atol=1e-15)


def test_von_mises_code_closed_form():
    k, kappa = 24, 100.0
    bump = np.exp(kappa * (np.cos(2 * np.pi * np.arange(k) / k) - 1))
    bump /= bump.sum()
    c = P.von_mises_code([0.0, 6 / 24, 0.5 / 24], k, kappa)
    np.testing.assert_allclose(c[0], bump, rtol=1e-12)
    np.testing.assert_allclose(c[1], np.roll(bump, 6), rtol=1e-12)
    assert c[2, 0] == pytest.approx(c[2, 1]) == pytest.approx(0.4994, abs=1e-4)  # between two


def test_centroid_angle_closed_form():
    n = 36
    centre = -math.pi + (np.arange(n) + 0.5) * 2 * math.pi / n
    for i in (0, 17, 18, 35):
        prof = np.zeros(n)
        prof[i] = 3.0
        assert P.centroid_angle(prof) == pytest.approx(centre[i], abs=1e-12)
    prof = np.zeros(n)
    prof[[17, 18]] = 1.0
    assert P.centroid_angle(prof) == pytest.approx(0.0, abs=1e-12)  # straddling straight ahead
    assert P.centroid_angle(np.zeros(n)) is None
    assert P.centroid_angle(-np.ones(n)) is None


# --------------------------------------------------------------------------- invariants


@settings(max_examples=200, deadline=None)
@given(theta=angles, n=rings)
def test_angle_round_trip(theta, n):
    code = P.angle_code(theta, n)
    assert code.min() >= 0.0 and code.max() <= 1.0
    assert wrapped(P.decode_angle(code) - theta) == pytest.approx(0.0, abs=1e-9)
    # the decode ignores a common gain and offset of the cells
    assert wrapped(P.decode_angle(3.0 * code + 7.0) - theta) == pytest.approx(0.0, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(x=coords, y=coords, n=rings, offset=st.floats(-10.0, 10.0))
def test_vector_round_trip(x, y, n, offset):
    code = P.vector_code((x, y), n)
    np.testing.assert_allclose(P.decode_vector(code), (x, y), atol=1e-9)
    np.testing.assert_allclose(P.decode_vector(code + offset), (x, y), atol=1e-9)
    # the code is linear: codes of a sum add, so HDA sets of successive legs can be summed
    np.testing.assert_allclose(P.vector_code((x, y), n) + P.vector_code((1.0, -2.0), n),
                               P.vector_code((x + 1.0, y - 2.0), n), atol=1e-12)
    # the code of a vector of length D at angle phi is D cos(phi - phi_j)
    np.testing.assert_allclose(code, math.hypot(x, y) * np.cos(math.atan2(y, x)
                                                               - P.preferred_angles(n)),
                               atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(x=st.floats(0.0, 1.0), k=st.integers(3, 36), kappa=st.floats(0.5, 200.0))
def test_von_mises_code_is_a_normalised_bump(x, k, kappa):
    c = P.von_mises_code([x], k, kappa)[0]
    assert c.sum() == pytest.approx(1.0) and (c >= 0).all()
    # the peak is on the channel nearest x (ties within rounding of a midpoint)
    nearest = round(x * k) % k
    assert c[nearest] == pytest.approx(c.max(), rel=1e-6)
    # shifting x by one channel rotates the code by one cell
    np.testing.assert_allclose(P.von_mises_code([x + 1.0 / k], k, kappa)[0], np.roll(c, 1),
                               atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(n=st.integers(3, 72), i=st.integers(0, 71), w=st.floats(0.1, 10.0))
def test_centroid_of_a_symmetric_bump_is_its_centre(n, i, w):
    i %= n
    prof = np.zeros(n)
    prof[i] = 2.0 * w
    prof[(i - 1) % n] = prof[(i + 1) % n] = w  # symmetric about sector i
    centre = -math.pi + (i + 0.5) * 2.0 * math.pi / n
    assert wrapped(P.centroid_angle(prof) - centre) == pytest.approx(0.0, abs=1e-9)
