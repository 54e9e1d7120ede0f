"""The SyntheticAnt across an episode's closing tick (docs/design.md §3), on the golden run.

The arena senses feeder contact at tick t and ends the episode; tick t + 1 is the closing
tick: the robot holds still, ``contact`` reaches the contextual module, whose ``step`` stores
the goal run (a ``sequence`` event), and the episode ends with ``end_tick = t + 1``.
``test_golden.py`` keeps the checked-in run equal to what the model does now.
"""

import numpy as np
import pytest


@pytest.fixture(scope="module")
def golden(request):
    with np.load(request.config.rootpath / "tests" / "data" / "golden_synthant.npz") as f:
        return dict(f)


def test_goal_runs_are_stored_by_step_on_the_closing_tick(golden):
    ends = golden["episodes/end_tick"]
    assert list(golden["episodes/outcome"]) == ["goal"] * len(ends)
    kind, tick = golden["events/kind"], golden["events/tick"]
    np.testing.assert_array_equal(tick[kind == "goal"], ends - 1)  # contact sensed at t
    np.testing.assert_array_equal(tick[kind == "sequence"], ends)  # stored at t + 1
    np.testing.assert_array_equal(golden["episodes/start_tick"][1:], ends[:-1] + 1)


def test_the_robot_holds_still_on_the_closing_tick(golden):
    pose, ticks = golden["modules/arena/pose"], golden["ticks"]
    rows = np.searchsorted(ticks, golden["episodes/end_tick"])
    assert (ticks[rows] == golden["episodes/end_tick"]).all()  # the closing tick is recorded
    np.testing.assert_array_equal(pose[rows], pose[rows - 1])
