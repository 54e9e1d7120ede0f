"""Subprocess helpers for tests/test_record.py (writers that the tests SIGKILL or steer).

Usage: python tests/_kill_writer.py MODE PATH [ARGS...]

stream PATH N FLUSH_SECONDS BACKGROUND
    Record ticks 0, 1, 2, ... forever with the values of :func:`expected_row`; print
    "flushed" after the first explicit flush. The test kills it at a random moment.
live PATH
    For each stdin line "K", record K more ticks, flush and print "flushed TOTAL"; close at EOF.
limits PATH
    Write an SWMR file that breaks two SWMR rules (an attribute and variable-length strings
    written after the switch), flush the datasets, print "ready" and wait to be killed.
hold PATH
    Open PATH as an SWMR reader, print "open", keep it open until stdin closes.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from neurosim.record import EpisodeSeries, Recorder, Series  # noqa: E402

EVENT_EVERY = 7
EPISODE_EVERY = 50
KINDS = ("encounter", "größe ✓")


def expected_act(tick: int, n: int) -> np.ndarray:
    """Row of groups/a/act at ``tick``: integers, so exact in float32."""
    return ((tick + np.arange(n)) % 65536).astype(np.float32)


def expected_pose(tick: int) -> np.ndarray:
    """Row of modules/arena/pose at ``tick``."""
    return np.array([tick, tick / 2, -tick], dtype=np.float64)


def expected_landmarks(episode: int) -> np.ndarray:
    """Row of modules/arena/landmarks for ``episode``."""
    return np.arange(4, dtype=np.float64).reshape(2, 2) + episode


def expected_event(tick: int) -> tuple[str, dict]:
    """Kind and payload of the event at ``tick`` (a multiple of EVENT_EVERY)."""
    return KINDS[(tick // EVENT_EVERY) % 2], {"tick": tick, "note": "ü" * (tick % 5)}


def make_recorder(path: str, n: int, flush_seconds: float, background: bool):
    act = np.zeros(n, dtype=np.float64)
    vm = np.zeros(n, dtype=np.float32)
    pose = np.zeros(3)
    rec = Recorder(
        path,
        {"system_name": "killtest", "seed": 7, "system_yaml": "name: killtest\n"},
        [
            Series("groups/a/act", act, attrs={"shape": [n, 1]}),
            Series("groups/a/vm", vm),
            Series("modules/arena/pose", pose, dtype="float64"),
        ],
        [EpisodeSeries("modules/arena/landmarks", (2, 2))],
        dt=0.5,
        flush_seconds=flush_seconds,
        background=background,
        buffer_bytes=64 << 10,
    )
    return rec, act, vm, pose


def step(rec, act, vm, pose, tick: int) -> None:
    act[:] = expected_act(tick, act.size)
    vm[:] = -act
    pose[:] = expected_pose(tick)
    rec.record(tick)
    if tick % EVENT_EVERY == 0:
        kind, payload = expected_event(tick)
        rec.event(tick, tick // EPISODE_EVERY, kind, payload)
    if tick % EPISODE_EVERY == EPISODE_EVERY - 1:
        e = tick // EPISODE_EVERY
        rows = {"modules/arena/landmarks": expected_landmarks(e)}
        rec.episode(e, tick - EPISODE_EVERY + 1, tick, "goal" if e % 2 else "timeout", rows)


def stream(path: str, n: str, flush_seconds: str, background: str) -> None:
    rec, act, vm, pose = make_recorder(path, int(n), float(flush_seconds), background == "1")
    rec.open()
    tick = 0
    while True:
        step(rec, act, vm, pose, tick)
        if tick == 20:
            rec.flush()
            print("flushed", flush=True)
        tick += 1


def live(path: str) -> None:
    rec, act, vm, pose = make_recorder(path, 16, 3600.0, True)
    rec.open()
    tick = 0
    for line in sys.stdin:
        for _ in range(int(line)):
            step(rec, act, vm, pose, tick)
            tick += 1
        rec.flush()
        print(f"flushed {tick}", flush=True)
    rec.close({"status": "ok"})


def limits(path: str) -> None:
    import h5py

    f = h5py.File(path, "w", libver="latest")
    f.attrs["early"] = 1
    vlen = f.create_dataset("vlen", (0,), maxshape=(None,), dtype=h5py.string_dtype(), chunks=(8,))
    fixed = f.create_dataset(
        "fixed", (0,), maxshape=(None,), dtype=h5py.string_dtype("utf-8", 16), chunks=(8,)
    )
    f.swmr_mode = True
    f.attrs["late"] = 2  # accepted by the writer, but not SWMR-safe
    for i in range(3):
        for ds, value in ((vlen, f"é{i}"), (fixed, f"é{i}".encode())):
            ds.resize((i + 1,))
            ds[i] = value
    vlen.flush()
    fixed.flush()
    print("ready", flush=True)
    time.sleep(600)


def hold(path: str) -> None:
    import h5py

    with h5py.File(path, "r", swmr=True):
        print("open", flush=True)
        sys.stdin.read()


if __name__ == "__main__":
    mode, *args = sys.argv[1:]
    {"stream": stream, "live": live, "limits": limits, "hold": hold}[mode](*args)
