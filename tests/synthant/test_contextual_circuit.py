"""The contextual layer wired into the SyntheticAnt (systems/synthant/contextual.yaml) and
experiment (a), landmark stability (systems/experiments/landmark_stability.yaml)."""

import numpy as np
import pytest

import neurosim
from neurosim.build import build
from neurosim.trace import Trace

EXPERIMENT = ("systems", "experiments", "landmark_stability.yaml")


@pytest.fixture(scope="module")
def experiment(request):
    return request.config.rootpath.joinpath(*EXPERIMENT)


def test_experiment_validates_and_builds(experiment):
    spec = neurosim.load(experiment)
    assert spec.episodes.count == 20
    assert spec.episodes.first_timeout == 90000 and spec.episodes.timeout == 9000
    arena = spec.processes["arena"].module.params
    (m,) = arena["manipulations"]
    assert m["from_run"] == 11 and m["min_shift"] == 0.5 and m["clearance"] == 0.2
    assert list(m["displace"]) == [f"L{i}" for i in range(1, 10)]  # L10 stays
    built = build(spec)
    assert "contextual" in built.modules
    for g in ("memory_turn", "vector_turn", "search_turn", "memory_on", "vector_on",
              "search_on", "explore_turn"):
        assert g in built.groups
    # the big channel groups are not recorded per tick
    assert not spec.record.groups.get("identity")


@pytest.fixture(scope="module")
def short_trace(short_ant_run):
    # the short runs of the plain ant (conftest.py): run 1 explores, runs 2-3 have a stored
    # nest->feeder vector and landmark memories
    return short_ant_run("/".join(EXPERIMENT), "episodes.first_timeout=9000",
                         "processes.arena.module.params.manipulations.0.from_run=2")


def test_later_runs_are_guided(short_trace):
    with Trace(short_trace) as tr:
        eps = tr.episodes
        assert len(eps) == 3 and all(e["outcome"] == "goal" for e in eps), eps
        # the first run stores a sequence at the feeder
        seqs = tr.events("sequence")
        assert any(s["episode"] == 0 for s in seqs)
        mode = tr.module("contextual", "mode")[:, 0]
        ticks = tr.ticks
        for e in eps[1:]:
            i0, i1 = np.searchsorted(ticks, [e["start_tick"], e["end_tick"]])
            m = mode[i0:i1 + 1]
            guided = np.isin(m, (1.0, 2.0)).mean()   # vector or memory
            assert guided > 0.5, (e, guided)
        # and the guidance reaches the wheels: vector_on/memory_on gates are recorded
        assert tr.group("vector_on")[np.searchsorted(ticks, eps[1]["start_tick"]) + 5, 0] == 1.0


def test_mode_is_the_winning_gate_of_the_circuit(short_trace):
    # mode(t) is the behaviour group's winner over the gates of tick t - 1: avoidance and the
    # odour approach win over the guidance whenever they are on
    with Trace(short_trace) as tr:
        mode = tr.module("contextual", "mode")[1:, 0]
        avoid = tr.group("avoid_on")[:-1, 0] > 0.5
        chemo = tr.group("chemo_on")[:-1, 0] > 0.5
        search = tr.group("search_on")[:-1, 0] > 0.5
        memory = tr.group("memory_on")[:-1, 0] > 0.5
        vector = tr.group("vector_on")[:-1, 0] > 0.5
        labels = list(tr.dataset_attrs("modules/contextual")["mode_labels"])
    codes = {name: float(code) for code, name in enumerate(labels)}
    # ticks where a sigmoid gate sits near its threshold are left out (graded, not 0 or 1)
    expected = np.select([avoid, chemo, search, memory, vector],
                         [codes["avoid"], codes["feeder_approach"], codes["search"],
                          codes["memory"], codes["vector"]], codes["explore"])
    assert avoid.sum() > 10 and chemo.sum() > 10
    assert (mode == expected).mean() > 0.99
    assert (mode[avoid] == codes["avoid"]).mean() > 0.99


def test_reliability_is_recorded_per_episode(short_trace):
    with Trace(short_trace) as tr:
        rel = tr.module("contextual", "reliability")
        assert rel.shape == (3, 10)
        ids = list(tr.dataset_attrs("modules/contextual/reliability")["landmark_ids"])
        assert ids == [f"L{i}" for i in range(1, 11)]
        seen = rel[~np.isnan(rel)]
        assert seen.size and ((seen >= 0) & (seen <= 1)).all()
        assert tr.events("manipulation")  # L1..L9 displaced from run 2 on
