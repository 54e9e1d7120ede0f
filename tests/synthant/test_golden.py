"""The golden SyntheticAnt trace: a short run of the whole ant with the contextual layer must
reproduce the checked-in tests/data/golden_synthant.npz (recipe in tools/update_golden.py)."""

import importlib.util

import numpy as np
import pytest

UPDATE = (
    "If this change of behaviour is intended, regenerate the golden file with\n"
    "    .venv/bin/python tools/update_golden.py\n"
    "and commit tests/data/golden_synthant.npz with the change, saying why the trace changed."
)


@pytest.fixture(scope="module")
def golden(golden_tool):
    with np.load(golden_tool.GOLDEN) as f:
        return dict(f)


@pytest.fixture(scope="module")
def runs(golden_tool, tmp_path_factory):
    """The golden recipe's trace on each backend (compiled only where numba imports)."""
    out = {}
    for backend in ("numpy", "compiled"):
        if backend == "compiled" and importlib.util.find_spec("numba") is None:
            continue
        with pytest.MonkeyPatch.context() as mp:
            mp.setenv("NEUROSIM_BACKEND", backend)
            out[backend] = golden_tool.collect(tmp_path_factory.mktemp(f"golden_{backend}"))
    return out


@pytest.fixture(params=["numpy", "compiled"])
def now(request, runs):
    if request.param not in runs:
        pytest.skip("numba is not installed")
    return runs[request.param]


def test_the_backends_give_the_same_bits(runs):
    # the golden file is compared with a tolerance (BLAS rounding differs between machines);
    # the two backends on one machine must agree exactly
    if "compiled" not in runs:
        pytest.skip("numba is not installed")
    a, b = runs["numpy"], runs["compiled"]
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].dtype == b[k].dtype and a[k].tobytes() == b[k].tobytes(), k


def test_the_ant_reproduces_the_golden_trace(golden_tool, golden, now):
    diffs = golden_tool.differences(now, golden)
    assert not diffs, "the SyntheticAnt trace changed:\n  " + "\n  ".join(diffs) + "\n" + UPDATE


def test_the_golden_run_exercises_the_contextual_layer(golden):
    # what makes the file worth comparing: three runs ending at the feeder, each storing a
    # sequence; after the first, memory guidance, a violation and a Lévy search. If a change
    # of behaviour loses one of them, choose another seed in tools/update_golden.py.
    assert list(golden["episodes/outcome"]) == ["goal"] * 3
    kinds = list(golden["events/kind"])
    assert kinds.count("sequence") == 3
    assert "violation" in kinds or "missing" in kinds
    later = golden["ticks"] > golden["episodes/end_tick"][0]
    assert golden["groups/memory_on/act"][later].max() > 0
    assert golden["groups/search_on/act"][later].max() > 0


def test_a_small_change_is_a_difference(golden_tool, golden):
    changed = {k: v.copy() for k, v in golden.items()}
    pose = changed["modules/arena/pose"]
    pose[len(pose) // 2, 0] += 1e-5  # 10 µm at one tick
    (line,) = golden_tool.differences(changed, golden)
    assert line.startswith("modules/arena/pose: 1 of") and f"first row {len(pose) // 2}" in line
    changed["events/kind"] = changed["events/kind"][::-1]
    assert any(d.startswith("events/kind") for d in golden_tool.differences(changed, golden))
