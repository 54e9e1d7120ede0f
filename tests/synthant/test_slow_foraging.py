"""Slow: the shipped SyntheticAnt forages and learns in arena A, several seeds (make test-slow)."""

import numpy as np
import pytest

from neurosim.cli import main
from neurosim.trace import Trace


def _durations(tr: Trace) -> np.ndarray:
    return np.array([(e["end_tick"] - e["start_tick"] + 1) * tr.dt for e in tr.episodes])


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_body_alone_finds_the_feeder_in_most_runs(root, tmp_path, seed):
    out = tmp_path / f"body{seed}.h5"
    assert main(["run", str(root / "systems" / "synthant" / "body.yaml"), "-o", str(out),
                 "--quiet", "--seed", str(seed)]) == 0
    with Trace(out) as tr:
        outcomes = [e["outcome"] for e in tr.episodes]
        assert len(outcomes) == 5
        # exploration is a random walk until odour is found: most, not all, runs succeed
        assert outcomes.count("goal") >= 4, outcomes


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_whole_ant_learns_the_route(root, tmp_path, seed):
    out = tmp_path / f"ant{seed}.h5"
    assert main(["run", str(root / "systems" / "synthant.yaml"), "-o", str(out), "--quiet",
                 "--seed", str(seed)]) == 0
    with Trace(out) as tr:
        outcomes = [e["outcome"] for e in tr.episodes]
        durations = _durations(tr)
        attrs = tr.dataset_attrs("modules/arena")
        route = float(np.hypot(*np.subtract(attrs["feeder"], attrs["nest"])))
    assert len(outcomes) == 10 and outcomes.count("goal") >= 9, outcomes
    # once the memory guides it, a run takes about the straight route's time (0.15 m/s)
    guided = np.median(durations[1:])
    assert guided < durations[0], durations
    assert guided < 1.5 * route / 0.15, (durations, route)
