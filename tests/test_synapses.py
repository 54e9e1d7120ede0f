"""Built-in synapse types pinned to hand-computed IQR answers (docs/iqr.md §3, §11.2).

The connection operation's job (gather x and y in place, attenuate, delay, sum) is mimicked
here by writing into the bound arrays before each call.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from neurosim.types.neurons import PyramidalApicalShunt
from neurosim.types.registry import SYNAPSES
from neurosim.types.synapses import ApicalShunt, FixedWeight, Hebbian
from tests._alloc import peak_allocated

pytestmark = pytest.mark.usefixtures("backend")  # every test on both backends


def make(T, n, **params):
    """Params, bound arrays and step of synapse type ``T`` with ``n`` synapses."""
    p = T.Params(**params)
    x = np.zeros(n)
    y = {name: np.zeros(n) for name in T.feedback}
    s = {name: np.zeros(n) for name in T.states}
    if "weight" in s:
        s["weight"][:] = T.initial_weight(p)  # what the builder does without ``weights:``
    out = np.full(n, np.nan)
    return p, x, y, s, out, T.make_step(p, x, y, s, out)


# --------------------------------------------------------------------------------------------
# registry, declarations, parameter models
# --------------------------------------------------------------------------------------------


def test_registered_names_and_declarations():
    assert SYNAPSES.get("fixed") is FixedWeight and FixedWeight.type_name == "fixed"
    assert SYNAPSES.get("hebbian") is Hebbian and Hebbian.type_name == "hebbian"
    assert SYNAPSES.get("apical_shunt") is ApicalShunt
    assert FixedWeight.linear and not Hebbian.linear and not ApicalShunt.linear
    assert FixedWeight.states == ("weight",) and FixedWeight.feedback == {}
    assert Hebbian.states == ("weight",) and Hebbian.feedback == {"postact": "act"}
    assert ApicalShunt.states == () and ApicalShunt.feedback == {"apical_shunt": "shunt"}
    # the apical shunt's feedback target exists on the pyramidal type
    assert "shunt" in PyramidalApicalShunt.feedback


def test_defaults():
    assert FixedWeight.Params().model_dump() == {"weight": 1.0}
    assert FixedWeight.initial_weight(FixedWeight.Params(weight=0.25)) == 0.25
    assert Hebbian.Params().model_dump() == {
        "learning_rate": 0.1,
        "decay": 0.0,
        "w_min": None,
        "w_max": None,
        "w_init": 0.0,
    }
    assert Hebbian.initial_weight(Hebbian.Params()) == 0.0  # IQR starts at 0
    assert Hebbian.initial_weight(Hebbian.Params(w_init=0.5)) == 0.5
    assert ApicalShunt.Params().model_dump() == {}


@pytest.mark.parametrize(
    "T, params",
    [
        (FixedWeight, {"weight": float("inf")}),
        (FixedWeight, {"weight": float("nan")}),
        (FixedWeight, {"weight": True}),
        (FixedWeight, {"wieght": 1.0}),
        (Hebbian, {"learning_rate": -0.1}),
        (Hebbian, {"decay": -0.5}),
        (Hebbian, {"w_max": float("inf")}),
        (Hebbian, {"w_min": 1.0, "w_max": 0.5}),
        (Hebbian, {"lrate": 0.1}),
        (ApicalShunt, {"weight": 1.0}),
    ],
)
def test_invalid_params(T, params):
    with pytest.raises(ValidationError):
        T.Params(**params)


def test_ranges_not_enforced_beyond_real_ones():
    assert FixedWeight.Params(weight=-3.0).weight == -3.0  # IQR's GUI range [-1, 1]
    assert Hebbian.Params(learning_rate=5.0, decay=2.0).decay == 2.0
    assert Hebbian.Params(w_min=0.5, w_max=0.5).w_max == 0.5
    assert Hebbian.Params(w_min=0.5, w_init=0.0).w_init == 0.0  # clipped at the first update


# --------------------------------------------------------------------------------------------
# fixed (§3.2)
# --------------------------------------------------------------------------------------------


def test_fixed_output_is_weight_times_x():
    _, x, _, s, out, step = make(FixedWeight, 3, weight=0.5)
    assert s["weight"].tolist() == [0.5, 0.5, 0.5]
    x[:] = [1.0, -2.0, 0.0]
    step()
    assert out.tolist() == [0.5, -1.0, 0.0]
    # per-synapse weights (explicit ``weights:``) replace the scalar
    s["weight"][:] = [2.0, 0.25, -1.0]
    x[:] = [0.5, 4.0, 3.0]
    step()
    assert out.tolist() == [1.0, 1.0, -3.0]
    assert s["weight"].tolist() == [2.0, 0.25, -1.0]  # never changes


# --------------------------------------------------------------------------------------------
# hebbian (§3.4)
# --------------------------------------------------------------------------------------------


def test_hebbian_iqr_trajectory():
    # w <- w + lrate*y*x, then o = w*x; w starts at 0, unbounded, no decay
    _, x, y, s, out, step = make(Hebbian, 3, learning_rate=0.5)
    assert s["weight"].tolist() == [0.0, 0.0, 0.0]
    x[:] = [1.0, 0.5, 0.0]
    ticks = [
        # y (post act),     expected w,           expected out
        ([1.0, 1.0, 1.0], [0.5, 0.25, 0.0], [0.5, 0.125, 0.0]),
        ([0.5, 0.0, 1.0], [0.75, 0.25, 0.0], [0.75, 0.125, 0.0]),
        ([2.0, 4.0, 0.0], [1.75, 1.25, 0.0], [1.75, 0.625, 0.0]),
    ]
    for post, w, o in ticks:
        y["postact"][:] = post
        step()
        assert s["weight"].tolist() == w
        assert out.tolist() == o


def test_hebbian_default_learning_rate_and_negative_activity():
    _, x, y, s, out, step = make(Hebbian, 2)  # lrate 0.1
    x[:] = [1.0, -1.0]
    y["postact"][:] = [1.0, 1.0]
    for k in range(1, 4):
        step()
        np.testing.assert_allclose(s["weight"], [0.1 * k, -0.1 * k], rtol=1e-12)
        np.testing.assert_allclose(out, [0.1 * k, 0.1 * k], rtol=1e-12)


def test_hebbian_unbounded_by_default():
    _, x, y, s, _, step = make(Hebbian, 1, learning_rate=1.0)
    x[:] = 1.0
    y["postact"][:] = 1.0
    for _ in range(10):
        step()
    assert s["weight"].tolist() == [10.0]


def test_hebbian_w_init():
    _, x, y, s, out, step = make(Hebbian, 2, learning_rate=0.5, w_init=0.25)
    assert s["weight"].tolist() == [0.25, 0.25]
    x[:] = [1.0, 0.0]
    y["postact"][:] = 1.0
    step()
    assert s["weight"].tolist() == [0.75, 0.25]
    assert out.tolist() == [0.75, 0.0]


def test_hebbian_decay_documented_rule():
    # dw = lrate*y*x - decay*w*y, with w the weight before the update
    _, x, y, s, out, step = make(Hebbian, 2, learning_rate=0.5, decay=0.25, w_init=1.0)
    x[:] = [1.0, 0.0]
    y["postact"][:] = [1.0, 1.0]
    step()  # w0 = 1 + 0.5 - 0.25 = 1.25; w1 = 1 - 0.25 = 0.75
    assert s["weight"].tolist() == [1.25, 0.75]
    assert out.tolist() == [1.25, 0.0]
    step()  # w0 = 1.25 + 0.5 - 0.3125; w1 = 0.75 - 0.1875
    assert s["weight"].tolist() == [1.4375, 0.5625]
    y["postact"][:] = 0.0
    step()  # no post activity: no learning and no decay
    assert s["weight"].tolist() == [1.4375, 0.5625]
    y["postact"][:] = 2.0
    x[:] = 0.0
    step()  # w <- w - 0.25*w*2 = w/2
    assert s["weight"].tolist() == [0.71875, 0.28125]


def test_hebbian_decay_converges_to_fixed_point():
    # fixed point of w + eta*y*x - eps*w*y: w* = eta*x/eps
    _, x, y, s, _, step = make(Hebbian, 1, learning_rate=0.2, decay=0.5)
    x[:] = 1.0
    y["postact"][:] = 1.0
    for _ in range(200):
        step()
    assert s["weight"][0] == pytest.approx(0.4)


def test_hebbian_bounds_clip_after_update():
    _, x, y, s, out, step = make(Hebbian, 2, learning_rate=1.0, w_min=-0.5, w_max=0.75)
    x[:] = [1.0, -1.0]
    y["postact"][:] = 0.5
    step()
    assert s["weight"].tolist() == [0.5, -0.5]
    step()  # unclipped [1.0, -1.0]
    assert s["weight"].tolist() == [0.75, -0.5]
    assert out.tolist() == [0.75, 0.5]  # the output uses the clipped weight


def test_hebbian_single_bound_and_w_init_outside():
    _, x, y, s, _, step = make(Hebbian, 1, learning_rate=0.5, w_max=1.0, w_init=2.0)
    assert s["weight"].tolist() == [2.0]
    step()  # x = y = 0: no change except the clip
    assert s["weight"].tolist() == [1.0]
    _, x, y, s, _, step = make(Hebbian, 1, learning_rate=1.0, w_min=0.0)
    x[:] = -1.0
    y["postact"][:] = 1.0
    step()
    assert s["weight"].tolist() == [0.0]


# --------------------------------------------------------------------------------------------
# apical shunt (§3.5)
# --------------------------------------------------------------------------------------------


def test_apical_shunt_output():
    _, x, y, _, out, step = make(ApicalShunt, 3)
    x[:] = [1.0, 0.5, 2.0]
    y["apical_shunt"][:] = [2.0, 4.0, -1.0]
    step()
    assert out.tolist() == [2.0, 2.0, -2.0]
    y["apical_shunt"][:] = 1.0
    step()
    assert out.tolist() == [1.0, 0.5, 2.0]


def test_apical_shunt_reads_pyramidal_shunt():
    # a pyramidal group of 2 cells with Mod = [0.5, 0.75]: shunt = [2, 4]
    n = 2
    s = {k: np.zeros(n) for k in PyramidalApicalShunt.all_states()}
    nstep = PyramidalApicalShunt.make_step(PyramidalApicalShunt.Params(), s, None)
    s["mod_in"][:] = [0.5, 0.75]
    nstep()
    # three synapses onto posts [0, 1, 1], gathered at delay 0 as the connection would
    post = np.array([0, 1, 1])
    _, x, y, _, out, step = make(ApicalShunt, 3)
    x[:] = [1.0, 1.0, 0.5]
    np.take(s["shunt"], post, out=y["apical_shunt"])
    step()
    assert out.tolist() == [2.0, 4.0, 2.0]


# --------------------------------------------------------------------------------------------
# closure contract
# --------------------------------------------------------------------------------------------

CASES = [
    (FixedWeight, {"weight": 0.5}),
    (Hebbian, {}),
    (Hebbian, {"decay": 0.1, "w_min": -1.0, "w_max": 1.0}),
    (ApicalShunt, {}),
]


@pytest.mark.parametrize("T, params", CASES)
def test_step_keeps_array_identity(T, params):
    p, x, y, s, out, step = make(T, 4, **params)
    bound = [x, out, *y.values(), *s.values()]
    for k in range(3):
        x[:] = k + 1.0
        for v in y.values():
            v[:] = 0.5
        step()
        assert np.isfinite(out).all()
    assert all(a is b for a, b in zip(bound, [x, out, *y.values(), *s.values()], strict=True))
    if "weight" in s:
        assert np.array_equal(out, s["weight"] * x)


@pytest.mark.parametrize("T, params", CASES)
def test_step_does_not_allocate_arrays(T, params):
    n = 20_000
    _, x, y, s, out, step = make(T, n, **params)
    x[:] = 0.5
    for v in y.values():
        v[:] = 0.5
    step()
    assert peak_allocated(lambda: [step() for _ in range(20)]) < 16_000


def test_make_step_rejects_bad_arrays():
    p = Hebbian.Params()
    n = 3
    good = dict(
        x=np.zeros(n), y={"postact": np.zeros(n)}, s={"weight": np.zeros(n)}, out=np.zeros(n)
    )
    with pytest.raises(ValueError, match="postact"):
        Hebbian.make_step(p, good["x"], {}, good["s"], good["out"])
    with pytest.raises(ValueError, match="weight"):
        Hebbian.make_step(p, good["x"], good["y"], {}, good["out"])
    with pytest.raises(ValueError, match="out"):
        Hebbian.make_step(p, good["x"], good["y"], good["s"], np.zeros(n + 1))
    with pytest.raises(ValueError, match="x"):
        FixedWeight.make_step(
            FixedWeight.Params(), np.zeros(n, dtype=np.float32), {}, good["s"], good["out"]
        )
