"""End to end: `neurosim run systems/synthant/body.yaml` (the body and lower layers) forages and
writes the normative trace."""

import numpy as np
import pytest

from neurosim.trace import Trace


@pytest.fixture(scope="module")
def ant_trace(short_ant_run):
    return short_ant_run("systems/synthant/body.yaml")


def test_trace_has_the_normative_arena_paths(ant_trace):
    with Trace(ant_trace) as tr:
        pose = tr.module("arena", "pose")
        assert pose.shape == (len(tr.ticks), 3)
        attrs = tr.dataset_attrs("modules/arena")
        assert list(attrs["size"]) == [3.0, 3.0]
        assert len(attrs["nest"]) == 2 and len(attrs["feeder"]) == 2
        ids = list(attrs["landmark_ids"])
        assert ids == [f"L{i}" for i in range(1, 11)]
        lm = tr.module("arena", "landmarks")
        assert lm.shape == (len(tr.episodes), 10, 2)
        assert list(tr.dataset_attrs("modules/arena/landmarks")["landmark_ids"]) == ids
        assert [e["index"] for e in tr.episodes] == list(range(len(tr.episodes)))
        for g in ("motor", "hda_global", "encounter", "identity"):
            assert tr.group(g).shape[0] == len(tr.ticks)


def test_the_ant_finds_the_feeder_and_starts_again_at_the_nest(ant_trace):
    with Trace(ant_trace) as tr:
        eps = tr.episodes
        goals = [e for e in eps if e["outcome"] == "goal"]
        assert len(goals) >= 2, eps
        pose = tr.module("arena", "pose")
        ticks = tr.ticks
        attrs = tr.dataset_attrs("modules/arena")
        nest, feeder = np.array(attrs["nest"]), np.array(attrs["feeder"])
        for e in eps:
            start = pose[np.searchsorted(ticks, e["start_tick"])]
            assert np.hypot(*(start[:2] - nest)) < 1e-9  # each run starts in the nest
        for e in goals:
            end = pose[np.searchsorted(ticks, e["end_tick"])]
            assert np.hypot(*(end[:2] - feeder)) < 0.05 + 0.035 + 0.01  # touching the feeder
        assert len(tr.events("goal")) == len(goals)


def test_path_integrator_tracks_the_pose(ant_trace):
    with Trace(ant_trace) as tr:
        u = np.stack([np.cos(np.pi * np.arange(8) / 4), np.sin(np.pi * np.arange(8) / 4)], 1)
        h = tr.group("hda_global")
        pose = tr.module("arena", "pose")
        e = tr.episodes[0]
        i0 = np.searchsorted(tr.ticks, e["start_tick"])
        i1 = np.searchsorted(tr.ticks, e["end_tick"])
        # the HDA sees each move two ticks late (module -> odometry group -> HDA)
        decoded = (2 / 8) * h[i1] @ u
        true = pose[i1 - 2, :2] - pose[i0, :2]
        dist = np.abs(np.diff(pose[i0:i1, :2], axis=0)).sum()
        # odometry and compass noise (5 %, 2 deg) and collisions: a few percent of the path
        assert np.hypot(*(decoded - true)) < 0.05 * dist + 0.05


def test_encounters_are_events_with_an_identity(ant_trace):
    with Trace(ant_trace) as tr:
        ev = tr.events("encounter")
        assert ev, "the ant passed no landmark"
        for e in ev:
            cells = e["payload"]["encounter_id"]["cells"]
            assert len(cells) >= 1
            # the latched onset size arrives on the edge: >= 8 px (>= 7.5 in the window)
            size = dict(zip(e["payload"]["encounter_size"]["cells"],
                            e["payload"]["encounter_size"]["values"], strict=True))
            assert all(size.get(k, 0.0) >= 7.5 for k in cells), e
