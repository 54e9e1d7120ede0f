"""`neurosim sweep`: grid, traces equal to direct runs, resume, errors, --scheduler; the driver."""

import json
import math

import h5py
import numpy as np
import pytest

from neurosim.cli import main
from neurosim.errors import ConfigError
from neurosim.sweep import Job, parse_grid, parse_seeds, plan, run_jobs, split_values, sweep

pytest.importorskip("distributed")

FIXED = "ticks=20"
SWEPT = "stimuli.0.values=1,0.5"  # the pulse height on the delay line's source


@pytest.fixture
def system(root):
    return root / "systems" / "examples" / "delay_line.yaml"


def datasets(path):
    """Every dataset of a trace as bytes (plus dtype and shape), and the root attrs."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                arr = obj[()]
                out[name] = (arr.dtype.str, arr.shape, np.asarray(arr).tobytes())
        f.visititems(visit)
        attrs = {k: f.attrs[k] for k in f.attrs if k != "created"}
    return out, attrs


def test_seeds_values_and_names():
    assert parse_seeds("3:6") == [3, 4, 5]
    assert parse_seeds("7") == [7]
    assert parse_seeds("1,4,10:12") == [1, 4, 10, 11]
    for bad in ("5:5", "a", "-1", "1:"):
        with pytest.raises(ConfigError):
            parse_seeds(bad)
    assert split_values("[1,2],[3]") == ["[1,2]", "[3]"]
    assert split_values("[1,2]") == ["[1,2]"]
    assert split_values('"a,b",{x: 1, y: 2}') == ['"a,b"', "{x: 1, y: 2}"]
    assert parse_grid(["ticks=20", "a.b=1, 2"]) == {"ticks": ["20"], "a.b": ["1", "2"]}
    for bad in (["seed=1,2"], ["a=1", "a=2"], ["a=1,1"], ["a=1,,2"], ["novalue"]):
        with pytest.raises(ConfigError):
            parse_grid(bad)
    runs = plan([7, 8], {"ticks": ["20"], "episodes.count": ["2", "3"], "w": ["[1, 2]"]})
    assert [r["name"] for r in runs[:2]] == ["seed0007__episodes.count=2",
                                             "seed0007__episodes.count=3"]
    assert runs[0]["overrides"] == ["ticks=20", "episodes.count=2", "w=[1, 2]"]
    assert len(runs) == 4 and len({r["name"] for r in runs}) == 4
    odd = plan([0], {"name": ["a b", "a/b"]})  # both sanitise to a_b: made unique
    assert len({r["name"] for r in odd}) == 2 and all("/" not in r["name"] for r in odd)


def test_sweep_writes_traces_equal_to_direct_runs(system, tmp_path):
    out = tmp_path / "sweep"
    assert main(["sweep", str(system), "--seeds", "0:3", "--set", FIXED, "--set", SWEPT,
                 "--workers", "2", "--quiet", "-o", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["system"]["name"] == "delay_line"
    assert summary["seeds"] == [0, 1, 2]
    assert summary["grid"] == {"ticks": [20], "stimuli.0.values": [1, 0.5]}
    assert summary["swept"] == ["stimuli.0.values"]
    assert (summary["runs_total"], summary["complete"], summary["failed"]) == (6, 6, 0)
    assert sorted(p.name for p in out.glob("*.h5")) == sorted(r["trace"] for r in summary["runs"])
    assert len(list(out.glob("*.h5"))) == 6 and not list(out.glob("*.part"))
    run = next(r for r in summary["runs"] if r["name"] == "seed0002__stimuli.0.values=0.5")
    assert run["seed"] == 2 and run["overrides"] == {"ticks": 20, "stimuli.0.values": 0.5}
    assert run["status"] == "complete" and run["error"] is None and run["ticks_run"] == 20
    assert run["episodes"] == {"count": 1, "outcomes": {"stopped": 1}}
    assert run["wall_time"] > 0 and run["started"] <= run["finished"]
    for seed, value in [(0, "1"), (2, "0.5")]:
        direct = tmp_path / f"direct{seed}.h5"
        assert main(["run", str(system), "-o", str(direct), "--seed", str(seed), "--quiet",
                     "--set", FIXED, "--set", f"stimuli.0.values={value}"]) == 0
        swept = out / f"seed{seed:04d}__stimuli.0.values={value}.h5"
        (d_data, d_attrs), (s_data, s_attrs) = datasets(direct), datasets(swept)
        assert d_data == s_data and d_attrs == s_attrs
    with h5py.File(out / "seed0000__stimuli.0.values=1.h5") as f:  # the pulse height differs
        act1 = f["groups/source/act"][2]
    with h5py.File(out / "seed0000__stimuli.0.values=0.5.h5") as f:
        assert np.allclose(f["groups/source/act"][2], act1 / 2)


def test_resume_recomputes_only_unfinished_runs(system, tmp_path):
    out = tmp_path / "sweep"
    grid = {"ticks": 20, "stimuli.0.values": [1, 0.5]}
    first = sweep(system, "0:3", grid, out, workers=2)
    assert first["submitted"] == 6 and first["complete"] == 6
    (out / "seed0001__stimuli.0.values=1.h5").unlink()
    with h5py.File(out / "seed0002__stimuli.0.values=0.5.h5", "r+") as f:
        f.attrs["status"] = "failed"  # as a run that did not finish
    (out / "seed0000__stimuli.0.values=1.h5.part").write_bytes(b"killed")  # a killed run's file
    second = sweep(system, "0:3", grid, out, workers=2)
    assert second["submitted"] == 2 and second["reused"] == 4 and second["complete"] == 6
    redone = {r["name"] for r in second["runs"] if not r["reused"]}
    assert redone == {"seed0001__stimuli.0.values=1", "seed0002__stimuli.0.values=0.5"}
    before = {r["name"]: r["finished"] for r in first["runs"]}
    for r in second["runs"]:  # kept runs keep their timestamps; redone ones are newer
        assert (r["finished"] == before[r["name"]]) == r["reused"]
    saved = json.loads((out / "summary.json").read_text())
    assert saved["submitted"] == 2 and [r["name"] for r in saved["runs"]] == list(before)
    # a different fixed override is a different system: nothing is reused
    third = sweep(system, "0:1", {"ticks": 21, "stimuli.0.values": [1, 0.5]}, out, workers=1)
    assert third["submitted"] == 2 and all(r["ticks_run"] == 21 for r in third["runs"])


def test_config_errors_exit_2_before_any_run(system, tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", str(system), "--seeds", "0:2", "--set", "tickz=20,30",
                 "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "unknown key 'tickz'" in err and "did you mean 'ticks'" in err
    assert not out.exists()
    # only the second value is invalid: still nothing runs
    assert main(["sweep", str(system), "--seeds", "0:2", "--set", FIXED, "--set",
                 "processes.line.groups.readout.neuron.probability=0.5,2", "-o", str(out)]) == 2
    assert "probability" in capsys.readouterr().err and not out.exists()
    bad = tmp_path / "bad.yaml"
    bad.write_text(system.read_text().replace("ticks: 40", "ticks: forty"))
    assert main(["sweep", str(bad), "--seeds", "0:2", "-o", str(out)]) == 2
    assert f"{bad}:10:8: error: ticks" in capsys.readouterr().err and not out.exists()
    assert main(["sweep", str(system), "--seeds", "3:1", "-o", str(out)]) == 2
    assert "empty seed range" in capsys.readouterr().err


def test_failed_run_is_reported_and_exits_1(system, tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", str(system), "--seeds", "0:2", "--set", FIXED,
                 "--set", "stimuli.0.values=1,.nan", "--workers", "2", "-o", str(out)]) == 1
    cap = capsys.readouterr()
    assert "run failed: seed0000__stimuli.0.values=.nan: non-finite value (nan)" in cap.err
    assert "4 run(s)" in cap.out and "2 complete, 2 failed" in cap.out
    summary = json.loads((out / "summary.json").read_text())
    failed = [r for r in summary["runs"] if r["status"] == "failed"]
    assert [r["seed"] for r in failed] == [0, 1]
    assert all("group 'source', state 'act'" in r["error"] for r in failed)
    assert all(r["ticks_run"] == 2 for r in failed)  # the failed trace keeps its rows
    with h5py.File(out / failed[0]["trace"]) as f:
        assert f.attrs["status"] == "failed"


def test_existing_scheduler(system, tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster:
        summary = sweep(system, [4, 5], [FIXED, SWEPT], tmp_path / "out",
                        scheduler=cluster.scheduler_address)
    assert summary["scheduler"] == cluster.scheduler_address and summary["workers"] is None
    assert summary["complete"] == 4 and summary["failed"] == 0
    assert {r["name"] for r in summary["runs"]} == {
        f"seed{s:04d}__stimuli.0.values={v}" for s in (4, 5) for v in ("1", "0.5")}


def test_driver_runs_on_two_workers_skips_done_jobs_and_reports_each_failure():
    jobs = [Job(f"sqrt{x}", math.sqrt, (float(x),)) for x in (0, 1, 4, 9)]
    jobs.append(Job("negative", math.sqrt, (-1.0,)))
    seen = []
    outcomes = run_jobs(jobs, workers=2, done=lambda job: job.name == "sqrt0",
                        on_result=seen.append)
    assert seen == outcomes  # reported here as each one arrives
    by_name = {o.job.name: o for o in outcomes}
    assert sorted(by_name) == ["negative", "sqrt1", "sqrt4", "sqrt9"]  # sqrt0 was done
    assert [by_name[f"sqrt{x}"].value for x in (1, 4, 9)] == [1.0, 2.0, 3.0]
    assert all(by_name[f"sqrt{x}"].ok for x in (1, 4, 9))
    bad = by_name["negative"]
    assert not bad.ok and bad.value is None and bad.error == "ValueError: math domain error"
    assert run_jobs(jobs, workers=2, done=lambda job: True) == []  # nothing to do: no cluster


def test_driver_starts_unknown_then_longest_jobs_first():
    calls = []

    def work(name):  # workers=0 runs here, in order, so a closure can record the order
        calls.append(name)
        if name == "fails":
            raise ConfigError("a bad parameter")
        return name

    jobs = [Job("short", work, ("short",), 1.0), Job("unknown", work, ("unknown",)),
            Job("long", work, ("long",), 5.0), Job("fails", work, ("fails",), 3.0)]
    outcomes = run_jobs(jobs, workers=0)
    assert calls == ["unknown", "long", "fails", "short"]
    assert [o.value for o in outcomes] == ["unknown", "long", None, "short"]
    assert outcomes[2].error == "error: a bad parameter"  # a neurosim error as it prints
    with pytest.raises(ValueError, match="unique"):
        run_jobs([jobs[0], jobs[0]], workers=0)
    with pytest.raises(ConfigError, match=">= 0"):
        run_jobs(jobs, workers=-1)


_CALLS: list[int] = []  # in a worker process: the jobs this process has run


def _timed(seconds):
    """A job: sleep, and say in which process, when, and as the how-manieth job of it."""
    import os
    import time

    _CALLS.append(1)
    start = time.monotonic()
    time.sleep(seconds)
    return os.getpid(), len(_CALLS), start, time.monotonic()


def test_driver_hands_out_the_longest_jobs_first_to_the_free_worker():
    # planned (longest first): long0 and long1 start together; mid when long1 ends (0.3 s),
    # short when long0 ends (0.9 s), on long0's worker (mid's still runs). Handed all at once,
    # dask ran each worker's share last-submitted first (short before mid) and balanced the
    # two only by stealing from the busy one.
    planned = {"long0": (4.0, 0.9), "long1": (3.0, 0.3), "mid": (2.0, 0.9), "short": (1.0, 0.1)}
    jobs = [Job(name, _timed, (sleep,), duration=d) for name, (d, sleep) in planned.items()]
    outcomes = run_jobs(jobs[::-1], workers=2)
    assert all(o.ok for o in outcomes)
    value = {o.job.name: o.value for o in outcomes}
    started = sorted(value, key=lambda n: value[n][2])
    assert set(started[:2]) == {"long0", "long1"} and started[2:] == ["mid", "short"]
    pid = {n: v[0] for n, v in value.items()}
    assert pid["mid"] == pid["long1"] != pid["long0"] == pid["short"]
    # each waited for its worker to free only a scheduler round trip
    assert value["mid"][2] - value["long1"][3] < 0.5
    assert value["short"][2] - value["long0"][3] < 0.5


def test_driver_workers_are_reused_single_threaded_processes(monkeypatch):
    import os

    from neurosim.sweep.driver import ONE_THREAD

    monkeypatch.setenv("NUMBA_NUM_THREADS", "2")  # the driver's own setting is kept
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    jobs = [Job(f"j{i}", _timed, (0.05,)) for i in range(6)]
    jobs.append(Job("env", os.environ.get, ("NUMBA_NUM_THREADS",)))
    jobs.append(Job("omp", os.environ.get, ("OMP_NUM_THREADS",)))
    outcomes = run_jobs(jobs, workers=2)
    runs = [o.value for o in outcomes if o.job.name.startswith("j")]
    pids = {pid for pid, *_ in runs}
    assert len(pids) <= 2  # two processes ran the six jobs: imports are paid once per worker
    for pid in pids:  # the module state of a process persists from one job to the next
        assert sorted(n for p, n, *_ in runs if p == pid) == list(
            range(1, 1 + sum(p == pid for p, *_ in runs)))
    env = {o.job.name: o.value for o in outcomes if not o.job.name.startswith("j")}
    assert env == {"env": ONE_THREAD["NUMBA_NUM_THREADS"], "omp": "1"}
    assert os.environ["NUMBA_NUM_THREADS"] == "2" and "OMP_NUM_THREADS" not in os.environ


def _run_counting_kernel_loads(path, seed, out):
    """A job: one sweep run; the process and its compiled kernels' loads and compiles so far."""
    import os

    from neurosim.compiled import kernels
    from neurosim.sweep import run_one

    status = run_one(path, seed, [FIXED], out)["status"]
    loads = sum(sum(d.stats.cache_hits.values()) + sum(d.stats.cache_misses.values())
                for d in vars(kernels).values() if hasattr(d, "stats"))
    return os.getpid(), status, loads


def test_workers_load_the_compiled_kernels_once_for_many_runs(system, tmp_path):
    pytest.importorskip("numba")
    jobs = [Job(f"run{s}", _run_counting_kernel_loads, (str(system), s, str(tmp_path / f"{s}.h5")))
            for s in range(4)]
    outcomes = run_jobs(jobs, workers=2)
    by_pid: dict[int, list[int]] = {}
    for o in sorted(outcomes, key=lambda o: o.job.name):
        pid, status, loads = o.value
        assert status == "complete"
        by_pid.setdefault(pid, []).append(loads)
    assert len(by_pid) <= 2
    for loads in by_pid.values():  # the first run of a worker loads (or compiles), no other
        assert loads[0] >= 1 and set(loads) == {loads[0]}
