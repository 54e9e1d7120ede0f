"""Slow: the shipped SyntheticAnt forages in arena A over several seeds (make test-slow)."""

import pytest

from neurosim.cli import main
from neurosim.trace import Trace


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_shipped_ant_finds_the_feeder_in_most_runs(root, tmp_path, seed):
    out = tmp_path / f"ant{seed}.h5"
    assert main(["run", str(root / "systems" / "synthant.yaml"), "-o", str(out), "--quiet",
                 "--seed", str(seed)]) == 0
    with Trace(out) as tr:
        outcomes = [e["outcome"] for e in tr.episodes]
        assert len(outcomes) == 5
        # exploration is a random walk until odour is found: most, not all, runs succeed
        assert outcomes.count("goal") >= 4, outcomes
