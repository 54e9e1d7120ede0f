"""An obstacle dead ahead is passed on the side the guidance turns to (contextual.yaml).

reactive.yaml alone turns left at an obstacle dead ahead. With the contextual layer the robot
goes round on its target's side: next to a block on the lower wall of arena C, left led down the
block's face into the corner with the wall (docs/model.md §1.2).
"""

import json

import numpy as np
import pytest

from neurosim.cli import main
from neurosim.trace import Trace

TICKS = 40
RAY_FROM = 20  # the guidance's turn is clamped before, the ray dead ahead from here on


def _avoid_turn(root, tmp_path, memory_turn: list[float] | None) -> np.ndarray:
    """avoid_turn [left, right] per tick of the whole ant, ray 0 clamped to 0.5 from RAY_FROM."""
    stimuli = [{"group": "prox", "mode": "clamp", "values": [0.5, 0, 0, 0, 0, 0, 0, 0],
                "from_tick": RAY_FROM, "to_tick": TICKS}]
    if memory_turn is not None:  # as the memory guidance turning left or right
        stimuli.append({"group": "memory_turn", "mode": "clamp", "values": memory_turn,
                        "from_tick": 0, "to_tick": RAY_FROM})
    system = tmp_path / "side.yaml"
    system.write_text(json.dumps({
        "neurosim": 1, "name": "side", "include": [str(root / "systems" / "synthant.yaml")],
        "stimuli": stimuli, "record": {"groups": {"avoid_turn": ["act"]}}}))
    out = tmp_path / "side.h5"
    assert main(["run", str(system), "-o", str(out), "--ticks", str(TICKS), "--quiet"]) == 0
    with Trace(out) as tr:
        return tr.group("avoid_turn")[:, :]


@pytest.mark.parametrize("memory_turn, side", [(None, 0), ([1.0, 0.0], 0), ([0.0, 1.0], 1)],
                         ids=["no guidance: left", "guidance left", "guidance right"])
def test_a_ray_dead_ahead_turns_the_robot_to_the_guidance_side(request, tmp_path, memory_turn,
                                                               side):
    turn = _avoid_turn(request.config.rootpath, tmp_path, memory_turn)
    held = turn[RAY_FROM + 3:]  # avoid_on and the turn cells follow the ray within 3 ticks
    assert (held[:, side] > 0.5).all() and (held[:, 1 - side] == 0).all(), turn[RAY_FROM:]
