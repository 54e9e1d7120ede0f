"""Reactive layer: homing along the PI home vector, and avoidance in corners."""

import numpy as np
import pytest

import neurosim
from neurosim.build import build
from neurosim.simulator import Simulator


def ant(root, extra_params="", stimuli=""):
    s = root / "systems" / "synthant"
    return f"""
neurosim: 1
name: reactive_test
dt: 0.0333333333333
seed: 4
include: [{s / 'world.yaml'}, {s / 'reactive.yaml'}, {s / 'adaptive.yaml'}, {s / 'pi.yaml'}]
processes:
  arena:
    module:
      params:
        arena: {{kind: explicit, width: 3.0, height: 3.0, nest: [1.5, 1.5], feeder: [2.0, 2.2],
                landmarks: []}}
        end_on_goal: false
        odour: {{sigma: 0.05}}     # a faint plume: chemosearch (which subsumes homing) stays out
        {extra_params}
{stimuli}
"""


def test_homing_returns_to_the_nest_along_the_home_vector(root):
    # explore for 30 s, then switch homing on (the `homing` cell clamped to 1)
    text = ant(root, stimuli="""stimuli:
  - {group: homing, mode: clamp, values: 1.0, from_tick: 900}
""")
    sim = Simulator(build(neurosim.loads(text)))
    arena = sim.built.modules["arena"].module
    sim.run(900)
    away = np.hypot(*(arena.pose[:2] - 1.5))
    assert away > 0.5  # the random walk took it away from the nest
    dist = []
    for _ in range(60):
        sim.run(30)
        dist.append(np.hypot(*(arena.pose[:2] - 1.5)))
    # it heads home: within the nest radius (0.1 m) plus PI drift, well before 60 s
    assert min(dist) < 0.2, dist
    first = next(i for i, d in enumerate(dist) if d < 0.2)
    # roughly straight: no slower than 1.5x the straight-line time at 0.15 m/s
    assert (first + 1) * 30 * (1 / 30) < 1.5 * away / 0.15 + 2


@pytest.mark.parametrize("x, y, heading", [
    (0.09, 0.09, 225.0), (2.91, 0.09, 315.0), (2.91, 2.91, 45.0), (0.09, 2.91, 135.0),
    (1.5, 0.09, 270.0), (0.09, 1.5, 170.0)])
def test_avoidance_gets_out_of_corners_and_off_walls(root, x, y, heading):
    # start facing into a corner or a wall, 5.5 cm from it: it must turn out and move on
    text = ant(root, extra_params=f"start: {{position: [{x}, {y}], heading_deg: {heading}}}")
    sim = Simulator(build(neurosim.loads(text)))
    arena = sim.built.modules["arena"].module
    sim.run(300)
    assert np.hypot(arena.pose[0] - x, arena.pose[1] - y) > 0.3
