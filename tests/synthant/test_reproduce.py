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


def test_jobs_slowest_experiment_first_with_measured_durations(reproduce, tmp_path):
    for key, seed, seconds in [("a", 1, 30.0), ("a", 2, 50.0), ("a", 3, 40.0), ("c", 1, 20.0)]:
        (tmp_path / key).mkdir(exist_ok=True)
        (tmp_path / key / f"seed_{seed}.json").write_text(json.dumps({"seconds": seconds}))
    (tmp_path / "b").mkdir()
    jobs = reproduce.jobs(tmp_path, ["b", "c", "a"], [1, 2, 3], quick=True)
    assert [j.name for j in jobs[:4]] == ["a-seed1", "a-seed2", "a-seed3", "c-seed1"]
    assert [j.args for j in jobs[-3:]] == [("b", s, str(tmp_path / "b"), True) for s in (1, 2, 3)]
    assert {j.args[0]: j.duration for j in jobs} == {"a": 40.0, "c": 20.0, "b": None}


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
