"""tools/reproduce_paper.py: its jobs for the shared driver (order, measured durations, resume)."""

import importlib.util
import json

import pytest


@pytest.fixture
def reproduce(root):
    path = root / "tools" / "reproduce_paper.py"
    spec = importlib.util.spec_from_file_location("reproduce_paper", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_jobs_longest_experiment_first_with_measured_durations(reproduce, tmp_path):
    # nothing measured yet: the typical durations, (a) then (b) then (c)
    fresh = reproduce.jobs(tmp_path, ["c", "b", "a"], [1, 2], quick=True)
    assert [j.name for j in fresh] == ["a-seed1", "a-seed2", "b-seed1", "b-seed2",
                                       "c-seed1", "c-seed2"]
    assert [j.duration for j in fresh[::2]] == [reproduce.TYPICAL_SECONDS[k] for k in "abc"]
    # (a) measured at 0.5x its typical time (median), (c) at 3x: the median of those ratios
    # (3x, the upper middle of two) scales the typical time of (b), which has none
    typical = reproduce.TYPICAL_SECONDS
    for key, seed, ratio in [("a", 1, 0.4), ("a", 2, 0.6), ("a", 3, 0.5), ("c", 1, 3.0)]:
        (tmp_path / key).mkdir(exist_ok=True)
        (tmp_path / key / f"seed_{seed}.json").write_text(
            json.dumps({"seconds": ratio * typical[key]}))
    (tmp_path / "b").mkdir()
    jobs = reproduce.jobs(tmp_path, ["b", "c", "a"], [1, 2, 3], quick=True)
    expected = {"a": 0.5 * typical["a"], "b": 3.0 * typical["b"], "c": 3.0 * typical["c"]}
    assert {j.args[0]: j.duration for j in jobs} == pytest.approx(expected)
    assert [j.name for j in jobs[:4]] == ["b-seed1", "b-seed2", "b-seed3", "c-seed1"]
    assert [j.args for j in jobs[-3:]] == [("a", s, str(tmp_path / "a"), True) for s in (1, 2, 3)]


def test_execute_runs_only_the_missing_seeds_and_reports_failures(reproduce, tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "seed_1.json").write_text("{}")  # finished on an earlier call
    calls = []

    def fake(key, seed, outdir, quick):
        calls.append((key, seed))
        if seed == 3:
            raise RuntimeError("diverged")
        return {}

    jobs = [reproduce.Job(f"a-seed{s}", fake, ("a", s, str(tmp_path / "a"), True))
            for s in (1, 2, 3)]
    outcomes = reproduce.execute(tmp_path, jobs, workers=0, progress=False)
    assert calls == [("a", 2), ("a", 3)]
    assert [o.error for o in outcomes] == [None, "RuntimeError: diverged"]
