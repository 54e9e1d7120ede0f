"""Streaming HDF5 recording (neurosim.record) and the Trace reader (neurosim.trace).

Pins the normative trace layout of docs/design.md §5, the crash-safety promise (a writer killed by
SIGKILL at any moment leaves a readable file with contiguous rows up to the last flush), and the
HDF5 SWMR behaviour that the recorder's design relies on.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import neurosim.record.stream as record_module
from neurosim.errors import ConfigError, SimulationError
from neurosim.record import EpisodeSeries, Recorder, Series
from neurosim.trace import Trace
from tests._alloc import peak_allocated
from tests._kill_writer import (
    EPISODE_EVERY,
    EVENT_EVERY,
    expected_act,
    expected_event,
    expected_landmarks,
    expected_pose,
)

pytestmark = pytest.mark.usefixtures("backend")  # every test on both backends

HELPER = Path(__file__).with_name("_kill_writer.py")
ROOT = Path(__file__).resolve().parents[1]


def spawn(*args: str, stdin=None) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen(
        [sys.executable, str(HELPER), *args],
        stdout=subprocess.PIPE,
        stdin=stdin,
        text=True,
        env=env,
    )


def wait_for(proc: subprocess.Popen, word: str) -> str:
    line = proc.stdout.readline()
    assert word in line, f"helper said {line!r} (exit code {proc.poll()})"
    return line


def root_attrs(**extra):
    attrs = {
        "neurosim_version": "0.1.0",
        "system_name": "demo",
        "seed": 3,
        "dt": 0.25,
        "created": "2024-01-01T00:00:00Z",
        "system_yaml": "neurosim: 1\nname: demo\n",
    }
    attrs.update(extra)
    return attrs


class Demo:
    """A small system: two groups (one with two states), an arena pose and landmarks."""

    def __init__(self, path, background=True, **kw):
        self.prox = np.zeros(8)
        self.motor = np.zeros(2)
        self.motor_vm = np.zeros(2)
        self.pose = np.zeros(3)
        series = [
            Series(
                "groups/prox/act",
                self.prox,
                attrs={"shape": [8, 1], "neuron_type": "linear_threshold"},
            ),
            Series("groups/motor/act", self.motor, attrs={"shape": [2, 1]}),
            Series("groups/motor/vm", self.motor_vm),
            Series(
                "modules/arena/pose",
                self.pose,
                dtype="float64",
                attrs={"columns": ["x", "y", "theta"]},
            ),
        ]
        self.rec = Recorder(
            path,
            root_attrs(),
            series,
            [EpisodeSeries("modules/arena/landmarks", (3, 2))],
            group_attrs={"modules/arena": {"size": [3, 3]}, "groups/prox": {"layer": "reactive"}},
            dt=0.25,
            background=background,
            **kw,
        )

    def step(self, tick):
        self.prox[:] = tick + np.arange(8)
        self.motor[:] = (tick, -tick)
        self.motor_vm[:] = (tick / 2, -tick / 2)
        self.pose[:] = (tick, 2 * tick, 0.5)
        self.rec.record(tick)


# -- layout ----------------------------------------------------------------------------------


@pytest.mark.parametrize("background", [True, False])
def test_round_trip_of_every_path_and_attr(tmp_path, background):
    path = tmp_path / "run.h5"
    demo = Demo(path, background=background)
    assert not path.exists(), "the constructor must not touch the file"
    demo.rec.open()
    for t in range(50):
        demo.step(t)
    demo.rec.episode(0, 0, 24, "goal", {"modules/arena/landmarks": np.full((3, 2), 1.5)})
    demo.rec.episode(1, 25, 49, "timeout", {})
    demo.rec.event(7, 0, "encounter", {"landmark": 2, "d": np.float32(0.5)})
    demo.rec.close({"ticks_run": 50, "status": "ok"})

    with h5py.File(path, "r") as f:  # a cleanly closed trace opens without swmr=True
        for key, value in root_attrs(ticks_run=50, status="ok").items():
            assert f.attrs[key] == value
        assert f.attrs["format"] == "neurosim-trace"
        assert f["ticks"].dtype == np.int64 and f["ticks"].shape == (50,)
        assert f["time"].dtype == np.float64
        np.testing.assert_array_equal(f["ticks"][:], np.arange(50))
        np.testing.assert_allclose(f["time"][:], np.arange(50) * 0.25)
        act = f["groups/prox/act"]
        assert act.dtype == np.float32 and act.shape == (50, 8)
        assert act.maxshape == (None, 8) and act.chunks[1:] == (8,)
        assert act.compression == "gzip" and act.shuffle
        assert list(act.attrs["shape"]) == [8, 1]
        assert act.attrs["neuron_type"] == "linear_threshold"
        np.testing.assert_array_equal(act[:], np.arange(50)[:, None] + np.arange(8))
        assert f["groups/motor/vm"].shape == (50, 2)
        assert f["modules/arena/pose"].dtype == np.float64
        assert list(f["modules/arena/pose"].attrs["columns"]) == ["x", "y", "theta"]
        assert list(f["modules/arena"].attrs["size"]) == [3, 3]
        assert f["groups/prox"].attrs["layer"] == "reactive"
        assert f["modules/arena/landmarks"].shape == (2, 3, 2)
        assert set(f["episodes"].dtype.names) == {"index", "start_tick", "end_tick", "outcome"}
        assert set(f["events"].dtype.names) == {"tick", "episode", "kind", "payload"}
        for name in ("ticks", "time", "episodes", "events", "groups/prox/act"):
            assert f[name].maxshape[0] is None, f"{name} must be resizable along time"

    with Trace(path) as tr:
        assert tr.attrs["system_name"] == "demo" and tr.attrs["seed"] == 3
        assert tr.system_yaml == "neurosim: 1\nname: demo\n"
        assert tr.dt == 0.25
        assert tr.groups == {"prox": {"act": (50, 8)}, "motor": {"act": (50, 2), "vm": (50, 2)}}
        assert tr.modules == {"arena": {"pose": (50, 3), "landmarks": (2, 3, 2)}}
        np.testing.assert_array_equal(tr.group("motor", "vm")[:, 0], np.arange(50) / 2)
        np.testing.assert_array_equal(tr.module("arena", "pose")[:, 1], 2 * np.arange(50))
        lm = tr.module("arena", "landmarks")
        assert (lm[0] == 1.5).all() and np.isnan(lm[1]).all(), "missing episode rows are NaN"
        assert tr.episodes == [
            {"index": 0, "start_tick": 0, "end_tick": 24, "outcome": "goal"},
            {"index": 1, "start_tick": 25, "end_tick": 49, "outcome": "timeout"},
        ]
        assert tr.events() == [
            {"tick": 7, "episode": 0, "kind": "encounter", "payload": {"landmark": 2, "d": 0.5}}
        ]
        assert tr.dataset_attrs("groups/prox/act")["neuron_type"] == "linear_threshold"


def test_attribute_values_are_converted(tmp_path):
    attrs = {
        "cfg": {"a": [1, 2]},
        "none": None,
        "names": ["x", "ÿ"],
        "ragged": [[1], [1, 2]],
        "flag": True,
        "grid": [[1, 2], [3, 4]],
    }
    with Recorder(tmp_path / "a.h5", attrs, []) as rec:
        rec.record(0)
    with Trace(tmp_path / "a.h5") as tr:
        a = tr.attrs
    assert json.loads(a["cfg"]) == {"a": [1, 2]} and a["none"] == "null"
    assert a["names"] == ["x", "ÿ"] and json.loads(a["ragged"]) == [[1], [1, 2]]
    assert a["flag"] is True and a["grid"] == [[1, 2], [3, 4]]


def test_zero_series_records_ticks_and_time(tmp_path):
    with Recorder(tmp_path / "z.h5", root_attrs(), [], dt=0.5) as rec:
        for t in range(10):
            rec.record(t)
    with Trace(tmp_path / "z.h5") as tr:
        np.testing.assert_array_equal(tr.ticks, np.arange(10))
        np.testing.assert_allclose(tr.time, np.arange(10) * 0.5)
        assert tr.groups == {} and tr.modules == {} and tr.episodes == [] and tr.events() == []
        assert "groups (0)" in tr.summary()


# -- flushing and memory ---------------------------------------------------------------------


@pytest.mark.parametrize("background", [True, False])
def test_row_counts_across_many_flushes(tmp_path, background):
    n, T = 300, 3000  # 873 rows per chunk: many flushes end inside a chunk
    src = np.zeros(n, dtype=np.float32)
    rec = Recorder(
        tmp_path / "m.h5",
        {},
        [Series("groups/g/act", src)],
        buffer_bytes=7 * (8 + 4 * n),
        background=background,
    )
    assert rec.block_rows == 7
    rec.open()
    for t in range(T):
        src[:] = t + np.arange(n)
        rec.record(t)
        if t % 1000 == 999:
            rec.flush()
            with Trace(tmp_path / "m.h5") as tr:  # an SWMR reader in the same process
                assert len(tr) == t + 1
    rec.close()
    with Trace(tmp_path / "m.h5") as tr:
        np.testing.assert_array_equal(tr.ticks, np.arange(T))
        np.testing.assert_array_equal(tr.group("g"), np.arange(T)[:, None] + np.arange(n))


def test_flush_by_time(tmp_path):
    now = [100.0]
    src = np.zeros(4)
    rec = Recorder(
        tmp_path / "t.h5", {}, [Series("groups/g/act", src)], flush_seconds=1.0,
        background=False, clock=lambda: now[0],
    )
    rec.open()

    def on_disk():
        with Trace(tmp_path / "t.h5") as tr:
            return len(tr), len(tr.events())

    for t in range(5):
        rec.record(t)
    now[0] += 0.999
    rec.record(5)
    assert on_disk() == (0, 0), "nothing is written before flush_seconds"
    now[0] += 0.002
    rec.record(6)
    assert on_disk() == (7, 0), "the first record after flush_seconds flushes"
    rec.event(6, 0, "x", {})
    assert on_disk() == (7, 0)
    now[0] += 1.5
    rec.event(6, 0, "y", {})  # events alone also respect the interval
    assert on_disk() == (7, 2)
    rec.close()


def test_memory_is_bounded_independent_of_run_length(tmp_path):
    n = 1000
    src = np.zeros(n, dtype=np.float32)

    def peak(T):
        rec = Recorder(
            tmp_path / f"b{T}.h5",
            {},
            [Series("groups/g/act", src)],
            buffer_bytes=256 << 10,
            background=False,
        )
        rec.open()

        def record_all() -> None:
            for t in range(T):
                src[0] = t
                rec.record(t)

        top = peak_allocated(record_all)
        rec.close()
        return rec.buffer_nbytes, top

    (buf_short, peak_short), (buf_long, peak_long) = peak(2_000), peak(40_000)
    assert buf_short == buf_long <= 256 << 10
    # 40k rows are 160 MB of float32; the Python heap during recording stays at a block.
    assert peak_long < 2 * buf_long + (1 << 20)
    assert peak_long < peak_short + (256 << 10)


# -- episodes and events ---------------------------------------------------------------------


def test_episodes_and_events_tables_with_unicode(tmp_path):
    path = tmp_path / "e.h5"
    with Recorder(path, {}, [], [EpisodeSeries("modules/m/ids", (2,), dtype="int64")]) as rec:
        rec.record(0)
        rec.event(0, 0, "größe ✓", {"text": "naïve 🐜", "arr": np.arange(3)})
        rec.event(1, 0, "mode", {"to": "search"})
        rec.event(2, 1, "größe ✓", {})
        rec.episode(0, 0, 1, "goal ✓", {"modules/m/ids": [4, 5]})
        rec.episode(1, 2, 3, "timeout")
        with pytest.raises(ValueError, match="unknown series"):
            rec.episode(2, 4, 5, "goal", {"modules/m/typo": [1, 2]})
        with pytest.raises(ValueError, match="shape"):
            rec.episode(2, 4, 5, "goal", {"modules/m/ids": [1, 2, 3]})
        with pytest.raises(ValueError, match="at most 64"):
            rec.event(3, 1, "ü" * 33, {})  # 66 bytes of UTF-8
        with pytest.raises(ValueError, match="payload"):
            rec.event(3, 1, "big", {"x": "a" * 5000})
        with pytest.raises(TypeError):
            rec.event(3, 1, "bad", {"x": object()})
    with Trace(path) as tr:
        assert [e["kind"] for e in tr.events()] == ["größe ✓", "mode", "größe ✓"]
        first = tr.events("größe ✓")[0]
        assert first["payload"] == {"text": "naïve 🐜", "arr": [0, 1, 2]}
        assert tr.events("mode")[0]["payload"] == {"to": "search"}
        assert tr.events("nothing") == []
        assert [e["outcome"] for e in tr.episodes] == ["goal ✓", "timeout"]
        np.testing.assert_array_equal(tr.module("m", "ids"), [[4, 5], [0, 0]])
        summary = tr.summary()
        assert "events: 3 (größe ✓ 2, mode 1)" in summary
        assert "episodes: 2 (goal ✓ 1, timeout 1)" in summary


# -- readers of a file that is still being written -------------------------------------------


def test_trace_on_an_open_file_in_the_same_process(tmp_path):
    path = tmp_path / "o.h5"
    demo = Demo(path)
    demo.rec.open()
    for t in range(30):
        demo.step(t)
    demo.rec.flush()
    with Trace(path) as tr:
        assert len(tr) == 30 and tr.groups["prox"]["act"] == (30, 8)
        assert "status: not closed" in tr.summary()
        for t in range(30, 45):
            demo.step(t)
        demo.rec.flush()
        # The same open Trace sees the new rows.
        np.testing.assert_array_equal(tr.ticks, np.arange(45))
        assert tr.group("prox").shape == (45, 8)
    demo.rec.close()


def test_trace_on_a_file_another_process_is_writing(tmp_path):
    path = tmp_path / "live.h5"
    proc = spawn("live", str(path), stdin=subprocess.PIPE)
    try:
        proc.stdin.write("120\n")
        proc.stdin.flush()
        wait_for(proc, "flushed 120")
        with Trace(path) as tr:
            np.testing.assert_array_equal(tr.ticks, np.arange(120))
            np.testing.assert_array_equal(tr.group("a")[119], expected_act(119, 16))
            proc.stdin.write("80\n")
            proc.stdin.flush()
            wait_for(proc, "flushed 200")
            assert len(tr) == 200 and tr.group("a", "vm").shape == (200, 16)
            assert len(tr.episodes) == 200 // EPISODE_EVERY
        proc.stdin.close()
        assert proc.wait(timeout=30) == 0
    finally:
        proc.kill()
        proc.wait()
    with Trace(path) as tr:
        assert tr.attrs["status"] == "ok" and len(tr) == 200


def test_close_adds_attrs_while_another_process_reads(tmp_path):
    path = tmp_path / "r.h5"
    src = np.zeros(3)
    rec = Recorder(path, {}, [Series("groups/g/act", src)])
    rec.open()
    rec.record(0)
    rec.flush()
    reader = spawn("hold", str(path), stdin=subprocess.PIPE)
    try:
        wait_for(reader, "open")
        rec.close({"status": "ok", "ticks_run": 1})
    finally:
        reader.stdin.close()
        reader.wait(timeout=30)
    with Trace(path) as tr:
        assert tr.attrs["status"] == "ok" and tr.attrs["ticks_run"] == 1


# -- crash safety ----------------------------------------------------------------------------


def check_killed_trace(path: Path, n: int) -> int:
    """Assert a killed writer's file holds contiguous, correct rows; return the row count."""
    with pytest.raises(OSError):
        h5py.File(path, "r").close()  # the SWMR-write flag stays set after a kill
    with h5py.File(path, "r", swmr=True) as f:
        k = f["ticks"].shape[0]
        for name in ("time", "groups/a/act", "groups/a/vm", "modules/arena/pose"):
            # /ticks is extended last at each flush, so no series can be shorter.
            assert f[name].shape[0] >= k, name
    with Trace(path) as tr:  # repairs it first: a plain file with the same rows
        ticks = tr.ticks
        assert len(ticks) == k >= 21, "the explicit flush after tick 20 must be on disk"
        np.testing.assert_array_equal(ticks, np.arange(k))
        np.testing.assert_allclose(tr.time, np.arange(k) * 0.5)
        act = tr.group("a")
        assert act.shape == (k, n)
        np.testing.assert_array_equal(act, expected_act(np.arange(k)[:, None], n))
        np.testing.assert_array_equal(tr.group("a", "vm"), -act)
        pose = tr.module("arena", "pose")
        np.testing.assert_array_equal(pose, np.stack([expected_pose(t) for t in range(k)]))
        episodes = tr.episodes
        assert [e["index"] for e in episodes] == list(range(len(episodes)))
        lm = tr.module("arena", "landmarks")
        assert lm.shape == (len(episodes), 2, 2)
        for e in range(len(episodes)):
            np.testing.assert_array_equal(lm[e], expected_landmarks(e))
        events = tr.events()
        assert [ev["tick"] for ev in events] == [EVENT_EVERY * i for i in range(len(events))]
        for ev in events:
            kind, payload = expected_event(ev["tick"])
            assert ev["kind"] == kind and ev["payload"] == payload
        assert "status: killed" in tr.summary()
    h5py.File(path, "r").close()
    return k


def test_sigkill_at_random_moments_leaves_contiguous_rows(tmp_path):
    rng = random.Random(20240601)
    rows = []
    for i in range(8):
        n = (64, 1000)[i % 2]
        background = "1" if i % 4 < 2 else "0"
        path = tmp_path / f"kill{i}.h5"
        proc = spawn("stream", str(path), str(n), "0.01", background)
        try:
            wait_for(proc, "flushed")
            # 0 s kills right after the first flush; later moments land in any phase of the
            # many 10 ms flushes (the writer flushes ~100 times a second).
            delay = 0.0 if i == 0 else rng.uniform(0.05, 1.2)
            proc.stdout.close()
            time.sleep(delay)
            proc.send_signal(signal.SIGKILL)
            assert proc.wait(timeout=30) == -signal.SIGKILL
        finally:
            proc.kill()
            proc.wait()
        rows.append(check_killed_trace(path, n))
    assert max(rows) > 500, f"the writer barely ran: {rows}"


def test_swmr_limitations_the_recorder_relies_on(tmp_path):
    """Pin the HDF5 SWMR behaviour behind the recorder's design (see neurosim.record).

    If HDF5 lifts one of these limits this test fails: the recorder would then be free to write
    closing attributes in SWMR mode or to use variable-length strings.
    """
    path = tmp_path / "limits.h5"
    proc = spawn("limits", str(path))
    try:
        wait_for(proc, "ready")
        with h5py.File(path, "r", swmr=True) as f:  # a live reader
            assert "late" not in f.attrs, "attribute created in SWMR mode is visible"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    with pytest.raises(OSError, match="already open for write"):
        h5py.File(path, "r").close()
    with h5py.File(path, "r", swmr=True) as f:
        assert f.attrs["early"] == 1
        assert "late" not in f.attrs, "attribute created in SWMR mode survived a kill"
        assert [s.decode() for s in f["fixed"][:]] == ["é0", "é1", "é2"]
        with pytest.raises(OSError):
            f["vlen"][:]  # variable-length strings written in SWMR mode: unreadable after a kill


# -- life cycle and errors -------------------------------------------------------------------


def test_close_is_idempotent_and_the_recorder_is_a_context_manager(tmp_path):
    path = tmp_path / "c.h5"
    with Recorder(path, {}, [Series("groups/g/act", np.ones(2))]) as rec:
        rec.record(0)
        assert not rec.closed
    assert rec.closed
    rec.close()
    rec.close({"status": "late"})  # a closed recorder ignores later calls
    with pytest.raises(RuntimeError):
        rec.record(1)
    with pytest.raises(RuntimeError):
        rec.open()
    with Trace(path) as tr:
        assert len(tr) == 1 and "status" not in tr.attrs
        tr.close()
    tr.close()

    never = Recorder(tmp_path / "never.h5", {}, [])
    with pytest.raises(RuntimeError):
        never.record(0)
    never.close()
    assert not (tmp_path / "never.h5").exists()


def test_open_truncates_an_existing_trace_even_a_killed_one(tmp_path):
    path = tmp_path / "again.h5"
    proc = spawn("stream", str(path), "8", "0.01", "1")
    try:
        wait_for(proc, "flushed")
    finally:
        proc.kill()
        proc.wait()
    for ticks in (5, 2):
        with Recorder(path, {}, [Series("groups/g/act", np.ones(2))]) as rec:
            for t in range(ticks):
                rec.record(t)
    with Trace(path) as tr:
        assert len(tr) == 2 and tr.groups == {"g": {"act": (2, 2)}}


def test_writer_errors_surface_as_simulation_errors(tmp_path, monkeypatch):
    for background in (True, False):
        rec = Recorder(
            tmp_path / f"w{background}.h5",
            {},
            [Series("groups/g/act", np.ones(2))],
            background=background,
        )
        rec.open()

        def broken(stream, rows):
            raise OSError("disk full")

        # fault injection: no public way makes a dataset append fail inside the writer
        monkeypatch.setattr(record_module._Stream, "append", broken)
        rec.record(0)
        with pytest.raises(SimulationError, match="disk full"):
            rec.flush()
        with pytest.raises(SimulationError, match="disk full"):
            rec.close()
        assert rec.closed
        rec.close()
        monkeypatch.undo()
        with Trace(tmp_path / f"w{background}.h5") as tr:  # the file was closed properly
            assert len(tr) == 0


def test_constructor_validates_series(tmp_path):
    with pytest.raises(ValueError, match="twice"):
        Recorder(tmp_path / "v.h5", {}, [Series("groups/a/act", np.ones(2))] * 2)
    with pytest.raises(ValueError, match="reserved"):
        Recorder(tmp_path / "v.h5", {}, [Series("ticks", np.ones(2))])
    with pytest.raises(ValueError, match="no elements"):
        Recorder(tmp_path / "v.h5", {}, [Series("groups/a/act", np.ones(0))])
    with pytest.raises(ConfigError, match="cannot create"):
        Recorder(tmp_path / "missing-dir" / "v.h5", {}, []).open()


def test_trace_rejects_what_is_not_a_trace(tmp_path):
    with pytest.raises(ConfigError, match="no such trace file"):
        Trace(tmp_path / "nope.h5")
    (tmp_path / "text.h5").write_text("name: not hdf5\n")
    with pytest.raises(ConfigError, match="not an HDF5 file") as info:
        Trace(tmp_path / "text.h5")
    assert str(info.value).startswith(str(tmp_path / "text.h5"))
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = 1
    with pytest.raises(ConfigError, match="no /ticks"):
        Trace(tmp_path / "other.h5")
    with pytest.raises(ConfigError, match="not a file"):
        Trace(tmp_path)


def test_trace_names_what_was_recorded_when_asked_for_something_else(tmp_path):
    path = tmp_path / "n.h5"
    demo = Demo(path)
    with demo.rec:
        demo.step(0)
    with Trace(path) as tr:
        with pytest.raises(ConfigError, match=r"recorded: motor, prox"):
            tr.group("motr")
        with pytest.raises(ConfigError, match=r"recorded: act, vm"):
            tr.group("motor", "u")
        with pytest.raises(ConfigError, match="arena"):
            tr.module("body", "pose")
        with pytest.raises(ConfigError, match="landmarks, pose"):
            tr.module("arena", "speed")


def test_tick_slices_select_by_tick_number(tmp_path):
    path = tmp_path / "s.h5"
    src = np.zeros(1)
    with Recorder(path, {}, [Series("groups/g/act", src)]) as rec:
        for t in range(0, 100, 2):  # record every 2nd tick
            src[0] = t
            rec.record(t)
    with Trace(path) as tr:
        np.testing.assert_array_equal(tr.group("g", ticks=slice(10, 20))[:, 0], range(10, 20, 2))
        np.testing.assert_array_equal(tr.group("g", ticks=slice(90, None, 2))[:, 0], [90, 94, 98])
        assert tr.group("g", ticks=slice(200, 300)).shape == (0, 1)
        with pytest.raises(ValueError):
            tr.group("g", ticks=slice(0, 10, -1))


def test_summary_describes_the_trace(tmp_path):
    path = tmp_path / "sum.h5"
    demo = Demo(path)
    demo.rec.open()
    for t in range(40):
        demo.step(t)
    demo.rec.episode(0, 0, 39, "goal", {})
    demo.rec.event(3, 0, "encounter", {})
    demo.rec.event(5, 0, "encounter", {})
    demo.rec.event(9, 0, "mode_change", {"to": "search"})
    demo.rec.close({"status": "ok"})
    with Trace(path) as tr:
        text = tr.summary()
    for expected in (
        "system: demo   seed: 3   dt: 0.25 s",
        "ticks: 40 recorded, 0..39 (0.000-9.750 s)",
        "status: ok",
        "groups (2):",
        "prox   act (40, 8)   shape [8, 1]  linear_threshold",
        "motor  act (40, 2), vm (40, 2)   shape [2, 1]",
        "arena  landmarks (1, 3, 2) per episode, pose (40, 3)",
        "episodes: 1 (goal 1)",
        "events: 3 (encounter 2, mode_change 1)",
        "neurosim_version: 0.1.0",
        "system_yaml: <23 chars, 3 lines>",
    ):
        assert expected in text, f"{expected!r} not in:\n{text}"


@settings(max_examples=30, deadline=None)
@given(
    n=st.integers(1, 40),
    block=st.integers(1, 12),
    chunk_cap=st.integers(1, 9),
    background=st.booleans(),
    ops=st.lists(
        st.one_of(
            st.tuples(st.just("record"), st.integers(1, 40)),
            st.tuples(st.sampled_from(["flush", "event", "episode"]), st.just(0)),
        ),
        max_size=25,
    ),
)
def test_any_sequence_of_calls_round_trips(n, block, chunk_cap, background, ops):
    """Blocks, flushes and chunk boundaries in any alignment give back exactly what went in."""
    with pytest.MonkeyPatch.context() as mp, tempfile.TemporaryDirectory() as tmp:
        mp.setattr(record_module, "MAX_CHUNK_ROWS", chunk_cap)  # chunks far smaller than blocks
        src = np.zeros(n, dtype=np.float32)
        path = Path(tmp) / "h.h5"
        rec = Recorder(
            path,
            {},
            [Series("groups/g/act", src)],
            [EpisodeSeries("modules/m/e", (2,))],
            buffer_bytes=block * (8 + 4 * n),
            background=background,
        )
        rec.open()
        tick, n_events, n_episodes = 0, 0, 0
        for op, count in ops:
            if op == "record":
                for _ in range(count):
                    src[:] = tick * 10 + np.arange(n)
                    rec.record(tick)
                    tick += 1
            elif op == "flush":
                rec.flush()
            elif op == "event":
                rec.event(tick, n_episodes, "k", {"i": n_events})
                n_events += 1
            else:
                rec.episode(n_episodes, 0, tick, "goal", {"modules/m/e": [n_episodes, -1]})
                n_episodes += 1
        rec.close()
        with Trace(path) as tr:
            np.testing.assert_array_equal(tr.ticks, np.arange(tick))
            np.testing.assert_array_equal(
                tr.group("g"), np.arange(tick)[:, None] * 10 + np.arange(n)
            )
            assert [e["payload"]["i"] for e in tr.events()] == list(range(n_events))
            assert [e["index"] for e in tr.episodes] == list(range(n_episodes))
            np.testing.assert_array_equal(tr.module("m", "e")[:, 0], np.arange(n_episodes))


def test_empty_row_shape_series(tmp_path):
    """A per-episode series of shape (0, 2) (an arena without landmarks) records and reads."""
    from neurosim.record import EpisodeSeries, Recorder
    from neurosim.trace import Trace

    rec = Recorder(tmp_path / "e.h5", {"system_name": "e"}, [],
                   [EpisodeSeries("modules/arena/landmarks", (0, 2))])
    rec.open()
    rec.episode(0, 0, 9, "goal", {"modules/arena/landmarks": np.zeros((0, 2))})
    rec.close()
    with Trace(tmp_path / "e.h5") as tr:
        assert tr.module("arena", "landmarks").shape == (1, 0, 2)
