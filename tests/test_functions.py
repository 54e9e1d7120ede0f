"""Delay and attenuation functions, pinned to hand-computed values of docs/iqr.md §4.4 / §11.5 and
IQR's ClsFunctions.h (C ``round`` for delays, truncating casts, A_max per type)."""

import math

import numpy as np
import pytest
from pydantic import ValidationError

from neurosim.errors import BuildError
from neurosim.types.functions import (
    FunBlock,
    FunGaussian,
    FunLinear,
    FunRandom,
    FunUniform,
    attenuations,
    delays,
    gains,
    round_half_away,
)
from neurosim.types.registry import FUNCTIONS


def rng(seed=0):
    return np.random.default_rng(seed)


D = np.array([0.0, 0.5, 1.0])


def test_registered_names_and_defaults():
    assert {"uniform", "linear", "gaussian", "block", "random"} <= set(FUNCTIONS.names())
    assert FUNCTIONS.get("uniform") is FunUniform
    assert FunUniform.Params().value == 0
    assert (FunLinear.Params().min, FunLinear.Params().max) == (0, 1)
    g = FunGaussian.Params()
    assert (g.min, g.max, g.sigma) == (0, 1, 0.5)
    b = FunBlock.Params()
    assert (b.min, b.max, b.width) == (0, 1, 1)
    assert FunRandom.Params().max == 0


def test_round_half_away_is_c_round():
    got = round_half_away(np.array([0.5, 1.5, 2.5, -0.5, -2.5, 0.49999999999999994, 2.4999, 3.0]))
    assert got.tolist() == [1, 2, 3, -1, -3, 0, 2, 3]


# -- uniform ----------------------------------------------------------------------------------


def test_uniform_defaults_give_gain_one_and_delay_zero():
    d = delays(FunUniform, None, D, rng())
    g = gains(FunUniform, {}, D, rng())
    assert d.dtype == np.int64 and d.tolist() == [0, 0, 0]
    assert g.dtype == np.float64 and g.tolist() == [1.0, 1.0, 1.0]


def test_uniform_values():
    assert delays(FunUniform, {"value": 4}, D, rng()).tolist() == [4, 4, 4]
    assert gains(FunUniform, FunUniform.Params(value=0.3), D, rng()) == pytest.approx([0.7] * 3)
    assert attenuations(FunUniform, {"value": 0.3}, D, rng())[1] == 1.0


def test_uniform_conversions_truncate_and_clamp_as_iqr():
    # Delay parameters are integers, so IQR's (int) cast only matters for raw values.
    p = FunUniform.DelayParams.model_construct(value=2.7)
    assert FunUniform.to_delay(p, np.array([2.7, -1.0])).tolist() == [2, 0]
    assert FunUniform.to_attenuation(p, np.array([0.4, -0.2])).tolist() == [0.4, 0.0]


def test_uniform_role_ranges():
    # value 5 is a fine delay but not an attenuation ([0, 1] in IQR)
    assert delays(FunUniform, FunUniform.Params(value=5), D, rng()).tolist() == [5] * 3
    with pytest.raises(BuildError, match="attenuation function 'uniform': value"):
        gains(FunUniform, FunUniform.Params(value=5), D, rng())
    with pytest.raises(BuildError, match="delay function 'uniform': value.*integer"):
        delays(FunUniform, {"value": 2.5}, D, rng())
    with pytest.raises(ValidationError):
        FunUniform.Params(value=1001)
    with pytest.raises(ValidationError):
        FunUniform.Params(valeu=1)


# -- linear -----------------------------------------------------------------------------------


def test_linear_attenuation_and_a_max():
    dist = np.array([0.0, 1.0, 2.0])
    alpha, a_max = attenuations(FunLinear, {"min": 0.2, "max": 1.0}, dist, rng())
    assert alpha == pytest.approx([0.2, 0.6, 1.0])
    assert a_max == 1.0
    assert gains(FunLinear, {"min": 0.2, "max": 1.0}, dist, rng()) == pytest.approx([0.8, 0.4, 0])
    # decreasing: A_max = max(min, max) = min
    g = gains(FunLinear, {"min": 1.0, "max": 0.5}, dist, rng())
    assert g == pytest.approx([0.0, 0.25, 0.5])


def test_linear_uses_largest_distance_of_the_connection():
    dist = np.array([3.0, 1.5, 0.0])
    alpha, _ = attenuations(FunLinear, {"min": 0, "max": 6}, dist, rng())
    assert alpha.tolist() == [6.0, 3.0, 0.0]


def test_linear_delay_rounds_half_away_from_zero():
    dist = np.array([0.0, 1.0, 2.0])
    # f = 0, 2.5, 5: C round gives 3 where np.rint would give 2
    assert delays(FunLinear, {"min": 0, "max": 5}, dist, rng()).tolist() == [0, 3, 5]
    # f = 0, 0.5, 1
    assert delays(FunLinear, {"min": 0, "max": 1}, dist, rng()).tolist() == [0, 1, 1]
    dist = np.arange(5.0)  # f = 1, 1.25, 1.5, 1.75, 2
    assert delays(FunLinear, {"min": 1, "max": 2}, dist, rng()).tolist() == [1, 1, 2, 2, 2]


@pytest.mark.parametrize("params", [{"min": 0, "max": 1}, {"min": 0.5, "max": 0.5}])
def test_linear_with_zero_max_distance_is_an_error(params):
    # IQR divides 0/0 and gets NaN (docs/iqr.md §8 item 8); here it is an error, always.
    with pytest.raises(BuildError, match="largest synapse distance"):
        gains(FunLinear, params, np.zeros(4), rng())
    with pytest.raises(BuildError, match="largest synapse distance"):
        delays(FunLinear, {"min": 0, "max": 1}, np.zeros(4), rng())


def test_linear_without_synapses_is_empty():
    assert delays(FunLinear, {}, np.zeros(0), rng()).shape == (0,)
    assert gains(FunLinear, {}, np.zeros(0), rng()).shape == (0,)


# -- gaussian ---------------------------------------------------------------------------------


def test_gaussian_is_inverted_and_a_max_is_the_largest_value():
    alpha, a_max = attenuations(FunGaussian, {}, D, rng())
    expected = [0.0, 1 - math.exp(-0.5), 1 - math.exp(-2.0)]
    assert alpha == pytest.approx(expected, abs=1e-15)
    assert a_max == pytest.approx(expected[-1], abs=1e-15)
    assert np.all(np.diff(alpha) > 0)  # far means more attenuation
    g = gains(FunGaussian, {}, D, rng())
    # the "Gaussian kernel" trick: gain A_max at δ = 0, 0 at the farthest synapse
    assert g[0] == pytest.approx(a_max) and g[-1] == 0.0
    assert g == pytest.approx([a_max - v for v in expected])


def test_gaussian_value_at_zero_is_twice_min_and_tends_to_max_plus_min():
    alpha, _ = attenuations(FunGaussian, {"min": 0.2, "max": 1.0}, np.array([0.0, 100.0]), rng())
    assert alpha == pytest.approx([0.4, 1.2])


def test_gaussian_a_max_starts_at_zero_and_alpha_is_clamped():
    # all values negative: f(0) = -2, f(inf) = -1.5; IQR's running max starts at 0
    p = {"min": -1.0, "max": -0.5}
    alpha, a_max = attenuations(FunGaussian, p, np.array([0.0, 100.0]), rng())
    assert a_max == 0.0 and alpha.tolist() == [0.0, 0.0]
    f = FunGaussian.evaluate(FunGaussian.Params(**p), np.array([0.0, 100.0]), rng())
    assert f == pytest.approx([-2.0, -1.5])


def test_gaussian_sigma_zero_is_replaced_by_1e_4():
    alpha, _ = attenuations(FunGaussian, {"sigma": 0}, np.array([0.0, 1e-4, 1.0]), rng())
    assert alpha == pytest.approx([0.0, 1 - math.exp(-0.5), 1.0])


def test_gaussian_delay():
    dist = np.array([0.0, 1.0, 2.0, 3.0])  # 5 - 5 exp(-d²/2) = 0, 1.97, 4.32, 4.94
    assert delays(FunGaussian, {"min": 0, "max": 5, "sigma": 1}, dist, rng()).tolist() == [
        0,
        2,
        4,
        5,
    ]
    with pytest.raises(BuildError, match="delay function 'gaussian': min"):
        delays(FunGaussian, FunGaussian.Params(min=-1), dist, rng())


def test_gaussian_delay_clamps_negative_values():
    p = FunGaussian.DelayParams.model_construct(min=-3, max=-1, sigma=0.5)
    assert FunGaussian.to_delay(p, np.array([-2.6, 0.4, 1.5])).tolist() == [0, 0, 2]


# -- block ------------------------------------------------------------------------------------


def test_block_threshold_is_integer_half_width():
    dist = np.array([0.0, 1.0, 1.0001, 2.0])
    p = {"min": 0.1, "max": 0.7, "width": 3}  # 3 // 2 = 1
    alpha, a_max = attenuations(FunBlock, p, dist, rng())
    assert alpha.tolist() == [0.1, 0.1, 0.7, 0.7]
    assert a_max == 0.7
    assert gains(FunBlock, p, dist, rng()) == pytest.approx([0.6, 0.6, 0.0, 0.0])
    # width 1 and width 0: only δ = 0 is inside
    for w in (0, 1):
        a, _ = attenuations(FunBlock, {"min": 0.1, "max": 0.7, "width": w}, D, rng())
        assert a.tolist() == [0.1, 0.7, 0.7]


def test_block_delay_and_a_max_of_decreasing_block():
    dist = np.array([0.0, 2.0, 2.5])
    assert delays(FunBlock, {"min": 2, "max": 7, "width": 4}, dist, rng()).tolist() == [2, 2, 7]
    _, a_max = attenuations(FunBlock, {"min": 0.9, "max": 0.2}, dist, rng())
    assert a_max == 0.9


# -- random -----------------------------------------------------------------------------------


def test_random_attenuation_is_quantised_uniform_and_ignores_distance():
    n = 20000
    dist = np.linspace(0, 5, n)
    alpha, a_max = attenuations(FunRandom, {"max": 0.5}, dist, rng(3))
    assert a_max == 1.0
    # one draw per synapse, in synapse order: rint(U * 5000) / 1e4
    assert np.array_equal(alpha, np.rint(rng(3).random(n) * 5000.0) / 10000.0)
    assert alpha.min() >= 0 and alpha.max() <= 0.5
    assert np.allclose(alpha * 1e4, np.round(alpha * 1e4))
    assert alpha.mean() == pytest.approx(0.25, abs=0.01)
    assert gains(FunRandom, {"max": 0.5}, dist, rng(3)) == pytest.approx(1.0 - alpha)


def test_random_end_points_are_half_as_likely():
    alpha, _ = attenuations(FunRandom, {"max": 0.0002}, np.zeros(40000), rng(1))
    freq = [np.mean(alpha == v) for v in (0.0, 0.0001, 0.0002)]
    assert freq == pytest.approx([0.25, 0.5, 0.25], abs=0.01)


def test_random_range_uses_truncated_max_times_1e4():
    # 0.043 * 1e4 = 429.99999999999994 -> (int) 429, so the largest value is 0.0429
    alpha, _ = attenuations(FunRandom, {"max": 0.043}, np.zeros(200000), rng(2))
    assert alpha.max() == pytest.approx(0.0429)


def test_random_delay_rounds_each_value():
    d = delays(FunRandom, {"max": 3}, np.zeros(60000), rng(4))
    assert d.dtype == np.int64 and set(np.unique(d)) == {0, 1, 2, 3}
    freq = [np.mean(d == k) for k in range(4)]
    assert freq == pytest.approx([1 / 6, 1 / 3, 1 / 3, 1 / 6], abs=0.01)
    assert delays(FunRandom, {}, np.zeros(5), rng()).tolist() == [0] * 5
    with pytest.raises(BuildError, match="attenuation function 'random': max"):
        gains(FunRandom, {"max": 2}, np.zeros(5), rng())


def test_params_reject_unknown_keys_and_bad_roles():
    with pytest.raises(BuildError, match="Extra inputs"):
        delays(FunBlock, {"min": 0, "max": 1, "height": 3}, D, rng())
    with pytest.raises(BuildError, match="mapping"):
        delays(FunBlock, 5, D, rng())
