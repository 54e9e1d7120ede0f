"""Traces under faults: killed writers, unwritable outputs, full disks, readers of live files.

* A killed run's trace (which only SWMR readers open) is made a plain, closed file by
  ``neurosim repair`` and by the next command that reads it, with every row up to the last
  flush and ``status: killed``; a trace a running process writes is never repaired.
* An output that cannot be written is refused with exit 2 before the build, touching nothing.
* A disk filling during a run ends it with exit 1 naming the trace and the tick; the rows up to
  the last flush stay readable (on a real small file system where the machine allows a mount,
  and with a write failing inside HDF5 on purpose).
* A reader process following a running trace only ever sees complete rows.
* Soak (slow): a long recorded run of the whole ant keeps its memory flat.
"""

from __future__ import annotations

import errno
import importlib.util
import logging
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

import neurosim.record.stream as stream_module
import neurosim.record.tracefile as tracefile_module
import neurosim.runner as runner_module
from neurosim.cli import main
from neurosim.trace import Trace
from tests._kill_writer import EPISODE_EVERY, expected_act, expected_pose

ROOT = Path(__file__).resolve().parents[1]
KILL_WRITER = Path(__file__).with_name("_kill_writer.py")
FOLLOW_READER = Path(__file__).with_name("_follow_reader.py")
WTA_RING = ROOT / "systems" / "examples" / "wta_ring.yaml"
#: 4096 random spikes a tick: rows that compress poorly, so a few MiB fill up in seconds
NOISE = """\
neurosim: 1
name: noise
dt: 0.01
ticks: 10000000
seed: 1
processes:
  p:
    groups:
      noise:
        shape: [64, 64]
        neuron: {type: random_spike, probability: 0.5}
record:
  groups:
    noise: [act]
"""


def spawn(script: Path, *args: str, stdin=None) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen([sys.executable, str(script), *args], stdout=subprocess.PIPE,
                            stdin=stdin, text=True, env=env)


def killed_trace(path: Path, n: int = 16) -> None:
    """Leave at ``path`` the trace of a writer SIGKILLed after its first explicit flush."""
    proc = spawn(KILL_WRITER, "stream", str(path), str(n), "0.01", "1")
    try:
        assert "flushed" in proc.stdout.readline()
        proc.send_signal(signal.SIGKILL)
        assert proc.wait(timeout=30) == -signal.SIGKILL
    finally:
        proc.kill()
        proc.wait()


def refused_by_plain_h5py(path: Path) -> bool:
    try:
        h5py.File(path, "r").close()
    except OSError as e:
        assert "open for write" in str(e)
        return True
    return False


def assert_killtest_rows(f: h5py.File, n: int = 16) -> int:
    """Check the rows of a ``_kill_writer`` trace are contiguous and right; return how many."""
    ticks = f["ticks"][:]
    k = len(ticks)
    assert k >= 21, "the explicit flush after tick 20 must be kept"
    np.testing.assert_array_equal(ticks, np.arange(k))
    for name in ("time", "groups/a/act", "groups/a/vm", "modules/arena/pose"):
        assert f[name].shape[0] == k, name  # what a killed flush wrote beyond is left out
    np.testing.assert_array_equal(f["groups/a/act"][:], expected_act(np.arange(k)[:, None], n))
    np.testing.assert_array_equal(f["modules/arena/pose"][-1], expected_pose(k - 1))
    assert f["modules/arena/landmarks"].shape[0] == f["episodes"].shape[0] <= k // EPISODE_EVERY
    return k


# -- killed runs -------------------------------------------------------------------------------


def test_repair_makes_a_killed_trace_a_plain_closed_file(tmp_path, capsys):
    path = tmp_path / "killed.h5"
    killed_trace(path)
    assert refused_by_plain_h5py(path)
    with h5py.File(path, "r", swmr=True) as f:
        attrs = dict(f.attrs)
        act_attrs = dict(f["groups/a/act"].attrs)

    assert main(["repair", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"{path}: repaired, " in out and "status: killed" in out

    with h5py.File(path, "r") as f:  # plain, closed: every HDF5 tool opens it
        k = assert_killtest_rows(f)
        assert f.attrs["status"] == "killed"
        for key, value in attrs.items():
            np.testing.assert_array_equal(f.attrs[key], value)
        assert f["groups/a/act"].attrs["shape"].tolist() == act_attrs["shape"].tolist()
        assert f["groups/a/act"].dims[0].label == "time"
        assert f["groups/a/act"].dims[0][0].name == "/time"  # the dimension scale survives
        assert len(f["events"]) > 0
    assert f"{k} rows up to tick {k - 1}" in out
    if shutil.which("h5dump"):  # HDF5's own tools open it (where installed)
        assert subprocess.run(["h5dump", "-H", str(path)], capture_output=True).returncode == 0
    assert not list(tmp_path.glob(".*repair*")), "the temporary copy is gone"

    before = path.read_bytes()
    assert main(["repair", str(path)]) == 0
    assert "closed properly, nothing to repair" in capsys.readouterr().out
    assert path.read_bytes() == before


def test_reading_a_killed_trace_repairs_it_with_a_notice(tmp_path, caplog, capsys):
    paths = [tmp_path / "a.h5", tmp_path / "b.h5"]
    for p in paths:
        killed_trace(p)
    with caplog.at_level(logging.WARNING, logger="neurosim"):
        assert main(["inspect", str(paths[0])]) == 0
        assert "status: killed" in capsys.readouterr().out
        with Trace(paths[1]) as tr:
            assert tr.attrs["status"] == "killed" and len(tr) >= 21
    notices = [r.getMessage() for r in caplog.records]
    assert len(notices) == 2
    for p, notice in zip(paths, notices, strict=True):
        assert notice.startswith(f"{p}: a killed run's trace, repaired (") and "\n" not in notice
        with h5py.File(p, "r") as f:
            assert_killtest_rows(f)
    caplog.clear()
    with Trace(paths[0]):  # repaired once: no notice again
        pass
    assert not caplog.records


def test_a_trace_being_written_is_neither_repaired_nor_overwritten(tmp_path, caplog, capsys):
    path = tmp_path / "live.h5"
    proc = spawn(KILL_WRITER, "live", str(path), stdin=subprocess.PIPE)
    try:
        proc.stdin.write("120\n")
        proc.stdin.flush()
        assert "flushed 120" in proc.stdout.readline()
        with caplog.at_level(logging.WARNING, logger="neurosim"), Trace(path) as tr:
            assert len(tr) == 120 and "status" not in tr.attrs
        assert not caplog.records
        assert refused_by_plain_h5py(path)  # still the writer's SWMR file

        assert main(["repair", str(path)]) == 2
        assert "a running process is writing this trace" in capsys.readouterr().err
        assert main(["run", str(WTA_RING), "-o", str(path), "-q"]) == 2
        assert "a running process is writing this trace" in capsys.readouterr().err

        proc.stdin.write("30\n")
        proc.stdin.flush()
        assert "flushed 150" in proc.stdout.readline()
        proc.stdin.close()
        assert proc.wait(timeout=30) == 0
    finally:
        proc.kill()
        proc.wait()
    with h5py.File(path, "r") as f:
        assert f.attrs["status"] == "ok" and len(f["ticks"]) == 150


def test_repair_refuses_what_is_not_a_trace(tmp_path, capsys):
    text = tmp_path / "notes.h5"
    text.write_text("not HDF5\n")
    assert main(["repair", str(text)]) == 2
    assert "not an HDF5 file" in capsys.readouterr().err
    assert main(["repair", str(tmp_path / "missing.h5")]) == 2
    assert "no such trace file" in capsys.readouterr().err
    assert text.read_text() == "not HDF5\n"


# -- unwritable output ---------------------------------------------------------------------------


def _mount(*args: str) -> bool:
    if os.geteuid() != 0 or not shutil.which("mount"):
        return False
    return subprocess.run(["mount", *args], capture_output=True).returncode == 0


@pytest.fixture
def readonly_dir(tmp_path):
    """A directory that refuses writes, holding a file ``old.h5``: a read-only file system
    for root (whom permissions do not stop), a mode-555 directory for other users."""
    d = tmp_path / "ro"
    d.mkdir()
    if os.geteuid() != 0:
        (d / "old.h5").write_bytes(b"keep me")
        d.chmod(0o555)
        yield d
        d.chmod(0o755)
        return
    if not _mount("-t", "tmpfs", "-o", "size=1m", "tmpfs", str(d)):
        pytest.skip("running as root where mount is refused: no read-only directory to test")
    try:
        (d / "old.h5").write_bytes(b"keep me")
        assert _mount("-o", "remount,ro", str(d))
        yield d
    finally:
        subprocess.run(["umount", "-l", str(d)], capture_output=True)


@pytest.fixture
def no_build(monkeypatch):
    """Make any build fail the test: the output must be refused before it."""

    def build(*args, **kw):
        raise AssertionError("the system was built before the output was checked")

    monkeypatch.setattr(runner_module, "build", build)


@pytest.mark.parametrize("case", ["directory", "missing directory", "file in a directory"])
def test_an_output_that_cannot_be_written_is_refused_before_the_build(tmp_path, capsys, case,
                                                                     no_build):
    if case == "directory":
        out = tmp_path / "traces.h5"
        out.mkdir()
        (out / "inside").write_text("x")
        want = "the output is a directory"
    elif case == "missing directory":
        out = tmp_path / "nowhere" / "run.h5"
        want = f"the output directory {out.parent} does not exist"
    else:
        (tmp_path / "plain").write_text("a file")
        out = tmp_path / "plain" / "run.h5"
        want = f"the output directory {out.parent} is not a directory"
    assert main(["run", str(WTA_RING), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{out}: error: ") and want in err
    if case == "directory":
        assert [p.name for p in out.iterdir()] == ["inside"]
    assert not (tmp_path / "nowhere").exists()


def test_an_output_in_a_read_only_directory_is_refused_before_the_build(readonly_dir, capsys,
                                                                       no_build):
    for name in ("new.h5", "old.h5"):
        out = readonly_dir / name
        assert main(["run", str(WTA_RING), "-o", str(out), "-q"]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"{out}: error: cannot write in the output directory "
                              f"{readonly_dir}: "), err
    assert sorted(p.name for p in readonly_dir.iterdir()) == ["old.h5"]
    assert (readonly_dir / "old.h5").read_bytes() == b"keep me"


# -- a full disk ---------------------------------------------------------------------------------


@pytest.fixture
def small_fs(tmp_path):
    """A 10 MiB file system (tmpfs), where the machine allows a mount."""
    d = tmp_path / "small"
    d.mkdir()
    if not _mount("-t", "tmpfs", "-o", "size=10m", "tmpfs", str(d)):
        pytest.skip("no small file system: mounting is refused here (the fault-injection "
                    "tests cover the same paths)")
    try:
        yield d
    finally:
        subprocess.run(["umount", "-l", str(d)], capture_output=True)


def failed_at(err: str, path: Path) -> int:
    """The tick a run's exit message names for the failed write of trace ``path``."""
    head = f"run failed: writing trace {path} failed at tick "
    assert err.startswith(head), err
    return int(err[len(head):].split(" ", 1)[0])


def test_a_full_disk_ends_the_run_with_the_trace_closed(small_fs, write, capsys):
    out = small_fs / "noise.h5"
    assert main(["run", str(write(NOISE)), "-o", str(out), "-q"]) == 1
    err = capsys.readouterr().err
    tick = failed_at(err, out)
    assert "No space left on device" in err and "the trace holds the rows before it" in err
    with h5py.File(out, "r") as f:  # closed normally: the flush was refused before HDF5 wrote
        assert f.attrs["status"] == "failed"
        np.testing.assert_array_equal(f["ticks"][:], np.arange(tick))
        assert f["groups/noise/act"].shape == (tick, 4096)
        assert set(np.unique(f["groups/noise/act"][:])) <= {0.0, 1.0}
    assert tick > 1000, "the disk held more than a few rows"


def test_a_disk_filling_inside_an_hdf5_write_keeps_the_rows_of_the_last_flush(
        small_fs, tmp_path, write, monkeypatch, caplog, capsys):
    # Another process filling the disk between the check and the write: HDF5 meets ENOSPC.
    monkeypatch.setattr(tracefile_module._TraceFile, "_check_space",
                        lambda self, block: 0)
    out = small_fs / "noise.h5"
    assert main(["run", str(write(NOISE)), "-o", str(out), "-q"]) == 1
    err = capsys.readouterr().err
    tick = failed_at(err, out)
    assert "No space left on device" in err
    assert refused_by_plain_h5py(out)  # abandoned as the failure left it, like a killed run's
    with caplog.at_level(logging.WARNING, logger="neurosim"), Trace(out) as tr:
        assert len(tr) == tick  # the disk is still full: read as it is, and said so
    assert "a killed run's trace, read as it is (cannot repair the trace: " in caplog.text
    copy = tmp_path / "copy.h5"
    shutil.copy(out, copy)  # where there is room
    assert main(["repair", str(copy)]) == 0
    with h5py.File(copy, "r") as f:
        np.testing.assert_array_equal(f["ticks"][:], np.arange(tick))
        assert f["groups/noise/act"].shape == (tick, 4096)
    assert tick > 1000


def test_a_write_failing_in_hdf5_at_a_chosen_tick(tmp_path, write, monkeypatch, capsys):
    """Fault injection where no small file system can be mounted: the same paths."""
    system = write(NOISE)
    reference = tmp_path / "reference.h5"
    assert main(["run", str(system), "-o", str(reference), "--ticks", "3000", "-q"]) == 0
    extend = stream_module._Stream._extend

    def failing(stream, rows):
        # /ticks is written last in a flush: the series of the failing block are on disk
        if stream.path == "ticks" and rows[-1] >= 2000:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        extend(stream, rows)

    monkeypatch.setattr(stream_module._Stream, "_extend", failing)
    out = tmp_path / "noise.h5"
    assert main(["run", str(system), "-o", str(out), "--ticks", "3000", "-q"]) == 1
    tick = failed_at(capsys.readouterr().err, out)
    assert 0 < tick <= 2000
    monkeypatch.undo()
    assert refused_by_plain_h5py(out)
    assert main(["repair", str(out)]) == 0
    with h5py.File(out, "r") as f, h5py.File(reference, "r") as ref:
        assert f.attrs["status"] == "killed"
        np.testing.assert_array_equal(f["ticks"][:], np.arange(tick))
        np.testing.assert_array_equal(f["groups/noise/act"][:],
                                      ref["groups/noise/act"][:tick])


# -- reading while writing -----------------------------------------------------------------------


def test_a_reader_process_following_a_running_trace_sees_only_complete_rows(tmp_path):
    path = tmp_path / "live.h5"
    writer = spawn(KILL_WRITER, "stream", str(path), "64", "0.002", "1")
    try:
        assert "flushed" in writer.stdout.readline()
        reader = spawn(FOLLOW_READER, str(path), "2", "64")
        try:
            line = reader.stdout.readline().strip()
            assert reader.wait(timeout=60) == 0
        finally:
            reader.kill()
            reader.wait()
    finally:
        writer.kill()
        writer.wait()
    assert line.startswith("ok "), line
    reads, most = map(int, line.split()[1:])
    assert reads >= 20 and most > 21, line  # it read often, and rows arrived meanwhile


# -- soak ----------------------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.timeout(1800)  # some 40 s alone; a loaded machine takes many times longer
def test_soak_a_long_recorded_run_keeps_its_memory_flat(tmp_path):
    spec = importlib.util.spec_from_file_location("soak", ROOT / "tools" / "soak.py")
    assert spec is not None and spec.loader is not None
    soak = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(soak)
    samples = soak.soak(tmp_path / "soak.h5", 100_000, 10_000)
    rss = [r for _, r in samples]
    # The first sample follows compilation and the first chunks; what follows must not grow
    # with the run (the recorder holds two fixed blocks; the engine allocates nothing a tick).
    # The resident size wanders by some 40 MiB between samples (tools/soak.py over 1e6 ticks:
    # 238-278 MiB, no trend), so the bound catches leaks from ~0.7 KiB a tick (2.7 times the
    # ant's whole row) up; tools/soak.py's ten times longer run is the finer measure.
    growth = max(rss[1:]) - rss[0]
    assert growth < 64 << 20, [f"{r / 2**20:.1f}" for r in rss]
