"""Built-in neuron types pinned to hand-computed IQR answers (docs/iqr.md §2, §11.1).

Inputs are chosen as dyadic fractions wherever a comparison is exact (thresholds, resets), so
the expected values are exact in binary floating point and the tests use ``==``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from neurosim.errors import SimulationError
from neurosim.types.neurons import (
    IntegrateFire,
    LinearThreshold,
    PyramidalApicalShunt,
    RandomSpike,
    Sigmoid,
)
from neurosim.types.registry import NEURONS
from tests._alloc import peak_allocated

pytestmark = pytest.mark.usefixtures("backend")  # every test on both backends

ALL = [LinearThreshold, IntegrateFire, RandomSpike, Sigmoid, PyramidalApicalShunt]


def make(T, n, rng=None, **params):
    """Zeroed states for ``n`` cells, the params and the step closure of type ``T``."""
    p = T.Params(**params)
    s = {name: np.zeros(n) for name in T.all_states()}
    rng = np.random.default_rng(0) if rng is None else rng
    return p, s, T.make_step(p, s, rng)


def tick(s, step, e=0.0, i=0.0, m=0.0):
    """What the group operation does each tick: write raw E, I, Mod in place, then step."""
    s["exc_in"][:] = e
    s["inh_in"][:] = i
    s["mod_in"][:] = m
    step()


class CountingRng:
    """A Generator stand-in that fails the test if the step draws any number."""

    def random(self, *args, **kwargs):
        raise AssertionError("the step drew random numbers")


# --------------------------------------------------------------------------------------------
# registry and parameter models
# --------------------------------------------------------------------------------------------


def test_registered_names():
    for name, T in [
        ("linear_threshold", LinearThreshold),
        ("integrate_fire", IntegrateFire),
        ("random_spike", RandomSpike),
        ("sigmoid", Sigmoid),
        ("pyramidal_apical_shunt", PyramidalApicalShunt),
    ]:
        assert NEURONS.get(name) is T
        assert T.type_name == name
        assert "act" in T.states and "act" in T.feedback
        assert set(T.feedback) <= set(T.all_states())


def test_iqr_defaults():
    membrane = dict(exc_gain=1.0, inh_gain=1.0, persistence=0.0, clip=False, vm_min=0.0, vm_max=1.0)
    assert LinearThreshold.Params().model_dump() == {
        **membrane,
        "probability": 1.0,
        "threshold": 0.0,
    }
    assert IntegrateFire.Params().model_dump() == {
        **membrane,
        "probability": 1.0,
        "threshold": 0.0,
        "spike_amplitude": 1.0,
        "reset": 0.0,
        "documented_spike": False,
    }
    assert RandomSpike.Params().model_dump() == {"probability": 0.3, "spike_amplitude": 1.0}
    assert Sigmoid.Params().model_dump() == {**membrane, "midpoint": 0.0, "slope": 1.0}
    assert PyramidalApicalShunt.Params().model_dump() == {
        "persistence": 0.0,
        "threshold": 0.0,
        "reset": 0.0,
    }


def test_states_and_rng_flags():
    assert LinearThreshold.states == ("vm", "act")
    assert IntegrateFire.states == ("vm", "act")
    assert RandomSpike.states == ("act",)
    assert Sigmoid.states == ("vm", "act")
    assert PyramidalApicalShunt.states == ("vm", "act", "shunt", "backprop")
    assert {"shunt", "backprop"} <= set(PyramidalApicalShunt.feedback)
    assert [T.uses_rng for T in ALL] == [True, True, True, False, False]


@pytest.mark.parametrize(
    "T, key, value",
    [
        (LinearThreshold, "probability", 1.5),
        (LinearThreshold, "probability", -0.1),
        (LinearThreshold, "persistence", 1.01),
        (LinearThreshold, "persistence", -0.5),
        (LinearThreshold, "exc_gain", -1.0),
        (IntegrateFire, "inh_gain", -0.1),
        (RandomSpike, "probability", 2.0),
        (Sigmoid, "persistence", 2.0),
        (PyramidalApicalShunt, "persistence", -0.1),
        (LinearThreshold, "threshold", float("nan")),
        (Sigmoid, "slope", float("inf")),
        (LinearThreshold, "threshold", True),  # a boolean is a typo, not 1.0
        (LinearThreshold, "thershold", 0.5),  # unknown keys are errors
        (PyramidalApicalShunt, "exc_gain", 1.0),  # IQR's pyramidal type has no gains
    ],
)
def test_real_ranges_enforced(T, key, value):
    with pytest.raises(ValidationError):
        T.Params(**{key: value})


@pytest.mark.parametrize(
    "T, params",
    [
        # IQR's GUI-only ranges: never enforced on load, so not enforced here
        (LinearThreshold, {"threshold": 1.5, "vm_max": 2.0, "vm_min": -1.0, "exc_gain": 20.0}),
        (LinearThreshold, {"threshold": -1.0}),
        (IntegrateFire, {"spike_amplitude": 2.0, "reset": 3.0}),
        (Sigmoid, {"slope": 3.0, "midpoint": -2.0}),
        (RandomSpike, {"spike_amplitude": -1.0}),
        (PyramidalApicalShunt, {"threshold": 5.0, "reset": 2.0}),
        (LinearThreshold, {"threshold": 1}),  # ints are numbers
    ],
)
def test_gui_ranges_not_enforced(T, params):
    p = T.Params(**params)
    for k, v in params.items():
        assert getattr(p, k) == v


def test_params_frozen():
    p = LinearThreshold.Params()
    with pytest.raises(ValidationError):
        p.threshold = 0.5


@pytest.mark.parametrize("T", [LinearThreshold, IntegrateFire, Sigmoid])
def test_check_clip_bounds(T):
    assert T.check(T.Params()) is None
    assert T.check(T.Params(vm_min=2.0, vm_max=1.0)) is None  # bounds unused without clip
    msg = T.check(T.Params(clip=True, vm_min=2.0, vm_max=1.0))
    assert msg is not None and "vm_min" in msg and "vm_max" in msg
    assert T.check(T.Params(clip=True, vm_min=1.0, vm_max=1.0)) is None


# --------------------------------------------------------------------------------------------
# linear threshold (§2.1)
# --------------------------------------------------------------------------------------------


def test_lt_defaults_rectify():
    # defaults: a = max(E - I, 0); negative potentials silenced by threshold 0
    _, s, step = make(LinearThreshold, 4)
    tick(s, step, e=[1.0, 0.5, 0.0, 0.25], i=[0.0, 1.0, 0.0, 0.25])
    assert s["vm"].tolist() == [1.0, -0.5, 0.0, 0.0]
    assert s["act"].tolist() == [1.0, 0.0, 0.0, 0.0]
    # a silenced cell is +0.0, not -0.0
    assert not np.signbit(s["act"]).any()


def test_lt_persistence_decay():
    _, s, step = make(LinearThreshold, 2, persistence=0.5)
    tick(s, step, e=[1.0, 2.0])
    expected_v = [[1.0, 2.0], [0.5, 1.0], [0.25, 0.5], [0.125, 0.25]]
    assert s["vm"].tolist() == expected_v[0]
    for v in expected_v[1:]:
        tick(s, step)  # no input: v(t) = 0.5 * v(t-1)
        assert s["vm"].tolist() == v
        assert s["act"].tolist() == v


def test_lt_persistence_with_input_and_inhibition():
    # v(t) = 0.75 v(t-1) + E - I, by hand
    _, s, step = make(LinearThreshold, 2, persistence=0.75)
    tick(s, step, e=[1.0, 0.0], i=[0.0, 1.0])  # v = [1, -1]
    tick(s, step, e=[0.5, 0.5])  # v = [0.75 + 0.5, -0.75 + 0.5] = [1.25, -0.25]
    assert s["vm"].tolist() == [1.25, -0.25]
    assert s["act"].tolist() == [1.25, 0.0]
    tick(s, step, e=[0.0, 1.0])  # v = [0.9375, -0.1875 + 1]
    assert s["vm"].tolist() == [0.9375, 0.8125]


def test_lt_clip():
    _, s, step = make(LinearThreshold, 3, clip=True, vm_min=-0.5, vm_max=1.0, threshold=-1.0)
    tick(s, step, e=[2.0, 0.0, 0.5], i=[0.0, 3.0, 0.0])
    assert s["vm"].tolist() == [1.0, -0.5, 0.5]
    assert s["act"].tolist() == [1.0, -0.5, 0.5]


def test_lt_clip_applies_after_persistence():
    _, s, step = make(LinearThreshold, 1, clip=True, vm_max=1.0, persistence=1.0)
    for _ in range(3):
        tick(s, step, e=0.75)  # 0.75, min(1.5,1)=1, min(1.75,1)=1
    assert s["vm"].tolist() == [1.0]


def test_lt_threshold_exactly_fires():
    _, s, step = make(LinearThreshold, 3, threshold=0.5)
    tick(s, step, e=[0.5, np.nextafter(0.5, 0.0), 0.75])
    assert s["act"].tolist() == [0.5, 0.0, 0.75]


def test_lt_negative_threshold_passes_negative_potential():
    _, s, step = make(LinearThreshold, 2, threshold=-1.0)
    tick(s, step, i=[0.5, 2.0])
    assert s["act"].tolist() == [-0.5, 0.0]


def test_lt_gains_overwrite_inputs():
    _, s, step = make(LinearThreshold, 2, exc_gain=2.0, inh_gain=0.5)
    tick(s, step, e=[1.0, 1.0], i=[1.0, 4.0])
    assert s["exc_in"].tolist() == [2.0, 2.0]
    assert s["inh_in"].tolist() == [0.5, 2.0]
    assert s["vm"].tolist() == [1.5, 0.0]
    assert s["act"].tolist() == [1.5, 0.0]
    # the gain applies to each tick's fresh raw input, not cumulatively
    tick(s, step, e=[1.0, 1.0], i=[1.0, 4.0])
    assert s["exc_in"].tolist() == [2.0, 2.0]


def test_lt_unit_gains_leave_inputs():
    _, s, step = make(LinearThreshold, 2)
    tick(s, step, e=[0.25, 0.5], i=[0.125, 0.0])
    assert s["exc_in"].tolist() == [0.25, 0.5] and s["inh_in"].tolist() == [0.125, 0.0]


def test_lt_probability_one_draws_nothing():
    p = LinearThreshold.Params()
    s = {k: np.zeros(3) for k in LinearThreshold.all_states()}
    step = LinearThreshold.make_step(p, s, CountingRng())
    tick(s, step, e=1.0)
    assert s["act"].tolist() == [1.0, 1.0, 1.0]


def test_lt_probability_zero_silences():
    _, s, step = make(LinearThreshold, 50, probability=0.0)
    for _ in range(5):
        tick(s, step, e=1.0)
        assert not s["act"].any()
        assert (s["vm"] == 1.0).all()  # the mask gates the output, not the potential


def test_lt_mask_is_u_ge_one_minus_p_on_the_given_stream():
    n, seed, prob = 64, 7, 0.3
    _, s, step = make(LinearThreshold, n, rng=np.random.default_rng(seed), probability=prob)
    ref = np.random.default_rng(seed)
    for _ in range(5):
        tick(s, step, e=0.5)
        u = ref.random(n)  # one draw of N per tick, mask m = [u >= 1 - P]
        assert s["act"].tolist() == np.where(u >= 1.0 - prob, 0.5, 0.0).tolist()


def test_lt_mask_statistics():
    n, ticks, prob = 1000, 30, 0.3
    _, s, step = make(LinearThreshold, n, rng=np.random.default_rng(12345), probability=prob)
    count = 0
    per_tick = []
    for _ in range(ticks):
        tick(s, step, e=1.0)
        k = int(np.count_nonzero(s["act"]))
        count += k
        per_tick.append(s["act"].copy())
    trials = n * ticks
    sd = math.sqrt(trials * prob * (1 - prob))
    assert abs(count - trials * prob) < 5 * sd  # binomial bound, 5 sigma
    # independent per tick: masks of consecutive ticks differ
    assert not np.array_equal(per_tick[0], per_tick[1])


# --------------------------------------------------------------------------------------------
# integrate & fire (§2.2)
# --------------------------------------------------------------------------------------------

IF_COMMON = dict(persistence=1.0, threshold=0.5, reset=0.375, spike_amplitude=0.5)


def test_if_code_behaviour_spike_one_reset_divided():
    # IQR code: a = [v >= th]; v -= vmReset * a / spkAmpl = 0.75 per spike
    _, s, step = make(IntegrateFire, 2, **IF_COMMON)
    e = [0.25, 0.125]
    vm, act = [], []
    for _ in range(5):
        tick(s, step, e=e)
        vm.append(s["vm"].tolist())
        act.append(s["act"].tolist())
    assert act == [[0, 0], [1, 0], [0, 0], [0, 1], [1, 0]]
    assert vm == [[0.25, 0.125], [-0.25, 0.25], [0.0, 0.375], [0.25, -0.25], [-0.25, -0.125]]


def test_if_documented_behaviour_spike_amplitude_reset():
    # manual: a = spkAmpl * [v >= th]; v -= vmReset per spike
    _, s, step = make(IntegrateFire, 2, documented_spike=True, **IF_COMMON)
    e = [0.25, 0.125]
    vm, act = [], []
    for _ in range(5):
        tick(s, step, e=e)
        vm.append(s["vm"].tolist())
        act.append(s["act"].tolist())
    assert act == [[0, 0], [0.5, 0], [0, 0], [0.5, 0.5], [0.5, 0]]
    assert vm == [[0.25, 0.125], [0.125, 0.25], [0.375, 0.375], [0.25, 0.125], [0.125, 0.25]]


def test_if_zero_spike_amplitude_does_no_reset():
    # IQR quirk: the reset is guarded by spkAmpl != 0, so the cell never resets
    _, s, step = make(
        IntegrateFire, 1, persistence=1.0, threshold=0.5, reset=0.5, spike_amplitude=0.0
    )
    for k in range(1, 4):
        tick(s, step, e=1.0)
        assert s["vm"].tolist() == [float(k)]
        assert s["act"].tolist() == [1.0]  # spike height is 1 whatever spkAmpl is


def test_if_zero_spike_amplitude_documented():
    # documented rule: height spkAmpl = 0, reset vmReset still subtracted per threshold crossing
    _, s, step = make(
        IntegrateFire,
        1,
        persistence=1.0,
        threshold=0.5,
        reset=0.5,
        spike_amplitude=0.0,
        documented_spike=True,
    )
    tick(s, step, e=1.0)
    assert s["vm"].tolist() == [0.5] and s["act"].tolist() == [0.0]
    tick(s, step, e=1.0)
    assert s["vm"].tolist() == [1.0]


def test_if_reset_after_clip_goes_below_vm_min():
    _, s, step = make(
        IntegrateFire,
        1,
        clip=True,
        vm_min=0.0,
        vm_max=1.0,
        threshold=0.5,
        reset=1.5,
        persistence=1.0,
    )
    tick(s, step, e=2.0)  # clip to 1, spike, v = 1 - 1.5
    assert s["vm"].tolist() == [-0.5] and s["act"].tolist() == [1.0]
    tick(s, step)  # next tick's clip brings it back to vm_min
    assert s["vm"].tolist() == [0.0] and s["act"].tolist() == [0.0]


def test_if_threshold_exactly_fires_and_negative_silenced():
    _, s, step = make(IntegrateFire, 3)  # threshold 0, reset 0
    tick(s, step, e=[0.0, 0.25, 0.0], i=[0.0, 0.0, 0.25])
    assert s["act"].tolist() == [1.0, 1.0, 0.0]


def test_if_gains_and_probability_zero():
    _, s, step = make(
        IntegrateFire, 2, exc_gain=4.0, inh_gain=2.0, probability=0.0, threshold=0.5, reset=1.0
    )
    tick(s, step, e=[0.25, 0.5], i=[0.25, 0.0])
    assert s["exc_in"].tolist() == [1.0, 2.0] and s["inh_in"].tolist() == [0.5, 0.0]
    assert s["act"].tolist() == [0.0, 0.0]
    assert s["vm"].tolist() == [0.5, 2.0]  # masked cells do not spike, so no reset


def test_if_mask_statistics_and_stream():
    n, prob, seed = 500, 0.3, 3
    _, s, step = make(IntegrateFire, n, rng=np.random.default_rng(seed), probability=prob)
    ref = np.random.default_rng(seed)
    total = 0
    for _ in range(20):
        tick(s, step, e=1.0)
        assert s["act"].tolist() == (ref.random(n) >= 1.0 - prob).astype(float).tolist()
        total += int(s["act"].sum())
    trials = n * 20
    assert abs(total - prob * trials) < 5 * math.sqrt(trials * prob * (1 - prob))


# --------------------------------------------------------------------------------------------
# random spike (§2.3)
# --------------------------------------------------------------------------------------------


def test_random_spike_probability_one_is_constant_and_draw_free():
    p = RandomSpike.Params(probability=1.0, spike_amplitude=0.75)
    s = {k: np.zeros(3) for k in RandomSpike.all_states()}
    step = RandomSpike.make_step(p, s, CountingRng())
    for _ in range(3):
        tick(s, step, e=[5.0, -5.0, 0.0], i=1.0)  # input is ignored
        assert s["act"].tolist() == [0.75, 0.75, 0.75]
    s["act"][:] = 0.0  # e.g. a clamp on an earlier tick does not persist
    step()
    assert s["act"].tolist() == [0.75, 0.75, 0.75]


def test_random_spike_probability_zero():
    _, s, step = make(RandomSpike, 100, probability=0.0)
    for _ in range(5):
        tick(s, step, e=1.0)
        assert not s["act"].any()


def test_random_spike_stream_and_statistics():
    n, seed = 2000, 99
    _, s, step = make(RandomSpike, n, rng=np.random.default_rng(seed), spike_amplitude=0.5)
    ref = np.random.default_rng(seed)
    total = 0
    for _ in range(10):
        tick(s, step, e=1.0)
        expected = np.where(ref.random(n) >= 1.0 - 0.3, 0.5, 0.0)  # default P = 0.3
        assert s["act"].tolist() == expected.tolist()
        total += int(np.count_nonzero(s["act"]))
    trials = n * 10
    assert abs(total - 0.3 * trials) < 5 * math.sqrt(trials * 0.3 * 0.7)


# --------------------------------------------------------------------------------------------
# sigmoid (§2.4)
# --------------------------------------------------------------------------------------------


def logistic(v, slope, mid):
    return 1.0 / (1.0 + math.exp(-4.0 * slope * (v - mid)))


def test_sigmoid_defaults():
    _, s, step = make(Sigmoid, 3)
    tick(s, step, e=[0.0, 1.0, 0.0], i=[0.0, 0.0, 1.0])
    assert s["vm"].tolist() == [0.0, 1.0, -1.0]
    assert s["act"][0] == 0.5
    np.testing.assert_allclose(s["act"], [0.5, logistic(1, 1, 0), logistic(-1, 1, 0)], rtol=1e-14)


def test_sigmoid_slope_midpoint_gains_persistence():
    _, s, step = make(
        Sigmoid, 2, slope=0.25, midpoint=0.5, persistence=0.5, exc_gain=2.0, inh_gain=0.5
    )
    v = [0.0, 0.0]
    for e, i in [([0.5, 0.25], [0.0, 1.0]), ([0.0, 1.0], [1.0, 0.0]), ([0.0, 0.0], [0.0, 0.0])]:
        tick(s, step, e=e, i=i)
        v = [0.5 * v[k] + 2.0 * e[k] - 0.5 * i[k] for k in range(2)]
        assert s["vm"].tolist() == v
        np.testing.assert_allclose(s["act"], [logistic(x, 0.25, 0.5) for x in v], rtol=1e-14)
    assert s["exc_in"].tolist() == [0.0, 0.0]
    assert v == [0.0, 1.0]


def test_sigmoid_clip():
    _, s, step = make(Sigmoid, 2, clip=True, vm_min=0.0, vm_max=1.0)
    tick(s, step, e=[3.0, 0.0], i=[0.0, 3.0])
    assert s["vm"].tolist() == [1.0, 0.0]
    np.testing.assert_allclose(s["act"], [logistic(1, 1, 0), 0.5], rtol=1e-14)


def test_sigmoid_known_points_without_random_numbers():
    # a = ½(1 + tanh(2 s (v − m))): a(m) = 1/2, a(m ± ln 3 / (4 s)) = 3/4 and 1/4, and the
    # tanh saturates to exactly 1 (0) once 2 s |v − m| >= 20
    slope, mid = 0.5, 0.25
    x = math.log(3.0) / (4.0 * slope)
    p = Sigmoid.Params(slope=slope, midpoint=mid)
    s = {k: np.zeros(5) for k in Sigmoid.all_states()}
    step = Sigmoid.make_step(p, s, CountingRng())  # fails if the step draws a number
    tick(s, step, e=[mid, mid + x, mid - x, mid + 20.0, 0.0], i=[0.0, 0.0, 0.0, 0.0, 20.0])
    assert s["act"][0] == 0.5
    np.testing.assert_allclose(s["act"][1:3], [0.75, 0.25], rtol=1e-15)
    assert s["act"][3:].tolist() == [1.0, 0.0]


def test_sigmoid_slope_is_the_derivative_at_the_midpoint():
    h = 1e-6
    for slope, mid in [(1.0, 0.0), (0.25, 0.5), (3.0, -1.0)]:
        _, s, step = make(Sigmoid, 2, slope=slope, midpoint=mid)
        tick(s, step, e=[mid + h, mid - h])
        assert (s["act"][0] - s["act"][1]) / (2 * h) == pytest.approx(slope, rel=1e-6)


# --------------------------------------------------------------------------------------------
# pyramidal with apical shunt (§2.5)
# --------------------------------------------------------------------------------------------


def test_pyramidal_trajectory():
    _, s, step = make(PyramidalApicalShunt, 2, persistence=0.5, threshold=0.5, reset=0.5)
    # tick 1: v = [0.75, 0.25] -> a = [1, 0] -> v = [0.25, 0.25]; backprop = a(0) = 0
    tick(s, step, e=[0.75, 0.25], m=[0.0, 0.5])
    assert s["act"].tolist() == [1.0, 0.0]
    assert s["vm"].tolist() == [0.25, 0.25]
    assert s["backprop"].tolist() == [0.0, 0.0]
    assert s["shunt"].tolist() == [1.0, 2.0]
    # tick 2: v = 0.5*0.25 + [0.25, 0.5] - [0, 0.25] = [0.375, 0.375] -> no spike
    tick(s, step, e=[0.25, 0.5], i=[0.0, 0.25], m=[-1.0, 0.75])
    assert s["act"].tolist() == [0.0, 0.0]
    assert s["vm"].tolist() == [0.375, 0.375]
    assert s["backprop"].tolist() == [1.0, 0.0]  # previous act
    assert s["shunt"].tolist() == [0.5, 4.0]
    # tick 3: v = 0.1875 + 0.5 = 0.6875 -> both spike (binary 1) -> v = 0.1875
    tick(s, step, e=0.5)
    assert s["act"].tolist() == [1.0, 1.0]
    assert s["vm"].tolist() == [0.1875, 0.1875]
    assert s["backprop"].tolist() == [0.0, 0.0]
    assert s["shunt"].tolist() == [1.0, 1.0]
    tick(s, step)
    assert s["backprop"].tolist() == [1.0, 1.0]
    assert s["act"].tolist() == [0.0, 0.0]


def test_pyramidal_has_no_gains_and_threshold_exact():
    _, s, step = make(PyramidalApicalShunt, 3, threshold=0.25)
    tick(s, step, e=[0.25, 0.125, 1.0], i=[0.0, 0.0, 1.0])
    assert s["exc_in"].tolist() == [0.25, 0.125, 1.0]  # inputs untouched
    assert s["act"].tolist() == [1.0, 0.0, 0.0]


def test_pyramidal_mod_above_one_gives_negative_shunt():
    _, s, step = make(PyramidalApicalShunt, 1)
    tick(s, step, m=2.0)
    assert s["shunt"].tolist() == [-1.0]


def test_pyramidal_mod_one_raises_and_leaves_states():
    _, s, step = make(PyramidalApicalShunt, 3, persistence=0.5)
    tick(s, step, e=[1.0, 0.0, 0.0], m=[0.5, 0.0, 0.0])
    before = {k: v.copy() for k, v in s.items() if k not in ("exc_in", "inh_in", "mod_in")}
    with pytest.raises(SimulationError) as info:
        tick(s, step, e=1.0, m=[0.0, 1.0, 1.0])
    msg = str(info.value)
    assert "shunt" in msg and "mod_in reached 1" in msg and "[1, 2]" in msg
    for k, v in before.items():
        assert s[k].tolist() == v.tolist(), k
    assert np.isfinite(s["shunt"]).all()


# --------------------------------------------------------------------------------------------
# closure contract: bound arrays, in-place updates, no allocation
# --------------------------------------------------------------------------------------------

RNG_PARAMS = {
    LinearThreshold: dict(probability=0.5, exc_gain=2.0, persistence=0.5, clip=True),
    IntegrateFire: dict(probability=0.5, reset=0.5, inh_gain=0.5),
    RandomSpike: dict(probability=0.5),
    Sigmoid: dict(persistence=0.5, clip=True, exc_gain=2.0),
    PyramidalApicalShunt: dict(persistence=0.5, reset=0.5),
}


@pytest.mark.parametrize("T", ALL)
def test_step_keeps_array_identity_and_reads_refilled_inputs(T):
    _, s, step = make(T, 4, **RNG_PARAMS[T])
    ids = {k: id(v) for k, v in s.items()}
    arrays = dict(s)
    vms = []
    for k in range(3):
        tick(s, step, e=0.25 * (k + 1), m=0.25)  # refill in place, as the group operation does
        if "vm" in s:
            vms.append(arrays["vm"].copy())
    assert {k: id(v) for k, v in s.items()} == ids
    assert all(s[k] is arrays[k] for k in s)
    # the closure saw each tick's refilled input through the arrays it bound at make time
    if vms:
        assert not np.array_equal(vms[0], vms[2])


@pytest.mark.parametrize("T", ALL)
def test_step_does_not_allocate_arrays(T):
    n = 20_000  # one float64 state is 160 kB; any temporary array would show up
    _, s, step = make(T, n, **RNG_PARAMS[T])
    s["exc_in"][:] = 0.75
    s["mod_in"][:] = 0.25
    step()  # warm-up
    assert peak_allocated(lambda: [step() for _ in range(20)]) < 16_000


def test_make_step_rejects_bad_arrays():
    p = LinearThreshold.Params()
    s = {k: np.zeros(3) for k in LinearThreshold.all_states()}
    s["vm"] = np.zeros(4)
    with pytest.raises(ValueError, match="vm"):
        LinearThreshold.make_step(p, s, np.random.default_rng())
    s["vm"] = np.zeros(3, dtype=np.float32)
    with pytest.raises(ValueError, match="vm"):
        LinearThreshold.make_step(p, s, np.random.default_rng())
    del s["vm"]
    with pytest.raises(ValueError, match="vm"):
        LinearThreshold.make_step(p, s, np.random.default_rng())


# --------------------------------------------------------------------------------------------
# invariants (hypothesis)
# --------------------------------------------------------------------------------------------

inputs = st.lists(st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3), min_size=1, max_size=5)
unit = st.floats(0.0, 1.0)
bounds = st.tuples(st.floats(-10, 10), st.floats(-10, 10)).map(sorted)


def test_sigmoid_persistence_closed_form():
    # constant input E with persistence p: v(t) = E (1 − p^t) / (1 − p), here 1 − 2^−t exactly,
    # and a(t) the logistic of it; without input v then halves each tick
    slope, mid = 0.25, 1.0
    _, s, step = make(Sigmoid, 1, persistence=0.5, slope=slope, midpoint=mid)
    for t in range(1, 8):
        tick(s, step, e=0.5)
        v = 1.0 - 2.0**-t
        assert s["vm"].tolist() == [v]
        np.testing.assert_allclose(s["act"], [logistic(v, slope, mid)], rtol=1e-14)
    tick(s, step)
    assert s["vm"].tolist() == [0.5 * (1.0 - 2.0**-7)]


@settings(max_examples=60, deadline=None)
@given(xs=inputs, th=st.floats(-10, 10), prob=unit, prs=unit, seed=st.integers(0, 2**32))
def test_lt_act_at_least_threshold_or_zero(xs, th, prob, prs, seed):
    _, s, step = make(
        LinearThreshold,
        3,
        rng=np.random.default_rng(seed),
        threshold=th,
        probability=prob,
        persistence=prs,
    )
    for x in xs:
        tick(s, step, e=x)
        a = s["act"]
        assert ((a == 0.0) | ((a >= th) & (a == s["vm"]))).all()


@settings(max_examples=60, deadline=None)
@given(
    xs=inputs,
    lohi=bounds,
    prs=unit,
    ge=st.floats(0, 10),
    T=st.sampled_from([LinearThreshold, Sigmoid]),
)
def test_clip_keeps_vm_in_bounds(xs, lohi, prs, ge, T):
    lo, hi = lohi
    _, s, step = make(T, 3, clip=True, vm_min=lo, vm_max=hi, persistence=prs, exc_gain=ge)
    for x in xs:
        tick(s, step, e=x, i=x[::-1])
        assert ((s["vm"] >= lo) & (s["vm"] <= hi)).all()


def test_probability_zero_and_one_draw_no_random_numbers():
    # the outcome is certain, so the group's stream is left untouched (and the group batches)
    for p in (0.0, 1.0):
        rng = np.random.default_rng(3)
        before = rng.bit_generator.state
        _, s, step = make(RandomSpike, 10, rng=rng, probability=p)
        step()
        assert rng.bit_generator.state == before
        assert s["act"].tolist() == [p] * 10
