"""HDA path integration (model.md §1.3): hda_global decodes to the displacement."""

import math

import numpy as np
import pytest

import neurosim
from neurosim.build import build
from neurosim.simulator import Simulator

DT = 1 / 30
N = 8
U = np.stack([np.cos(2 * np.pi * np.arange(N) / N), np.sin(2 * np.pi * np.arange(N) / N)], 1)


def decode(act):
    return (2 / N) * act @ U


def system(root, track, extra=""):
    pi = root / "systems" / "synthant" / "pi.yaml"
    return f"""
neurosim: 1
name: pi_test
dt: {DT!r}
plugins: [synthant]
include: [{pi}]
processes:
  arena:
    module:
      type: synthant.arena
      params:
        arena: {{kind: explicit, width: 3.0, height: 3.0, nest: [0.5, 0.5], feeder: [2.9, 2.9],
                landmarks: []}}
        replay: {track}
        end_on_goal: false
        motor: {{speed_noise: 0.0, omega_noise: 0.0}}
        compass: {{noise_deg: 0.0}}
        odometry: {{noise: 0.0}}
        odour: {{noise: 0.0}}
      inputs: {{}}
      outputs: {{compass: compass, odometry_code: odometry_code}}
    groups:
      compass: {{shape: [8, 1]}}
      odometry_code: {{shape: [8, 1]}}
      encounter_start: {{shape: [1, 24]}}
{extra}
"""


def write_track(path, vertices, speed=0.15, turn_rate=2.0):
    """A polyline driven leg by leg: turn in place at each vertex, then straight; every
    vertex falls on a tick so that no tick mixes turning and moving."""
    rows = []
    k = 0
    x, y = vertices[0]
    heading = math.atan2(vertices[1][1] - y, vertices[1][0] - x)
    rows.append((0, x, y, heading))
    for (x1, y1) in vertices[1:]:
        target = math.atan2(y1 - y, x1 - x)
        turn = (target - heading + math.pi) % (2 * math.pi) - math.pi
        k += max(1, math.ceil(abs(turn) / (turn_rate * DT)))
        heading += turn
        rows.append((k, x, y, heading))
        k += max(1, math.ceil(math.hypot(x1 - x, y1 - y) / (speed * DT)))
        x, y = x1, y1
        rows.append((k, x, y, heading))
    with open(path, "w") as f:
        f.write("t,x,y,heading\n")
        for k, x, y, h in rows:
            f.write(f"{k * DT!r},{float(x)!r},{float(y)!r},{float(h)!r}\n")
    return k


def run_track(root, tmp_path, vertices):
    track = tmp_path / "track.csv"
    ticks = write_track(track, vertices)
    sim = Simulator(build(neurosim.loads(system(root, track))))
    start = sim.built.modules["arena"].module.pose[:2].copy()
    sim.run(ticks + 5)
    end = sim.built.modules["arena"].module.pose[:2].copy()
    return sim, end - start


def test_noiseless_random_path_decodes_to_the_displacement(root, tmp_path):
    rng = np.random.default_rng(7)
    vertices = [(0.5, 0.5)] + [tuple(p) for p in rng.uniform(0.3, 2.7, size=(12, 2))]
    sim, true = run_track(root, tmp_path, vertices)
    a = sim.built.groups["hda_global"].states["act"]
    np.testing.assert_allclose(decode(a), true, atol=1e-9)
    np.testing.assert_allclose(true, np.subtract(vertices[-1], vertices[0]), atol=1e-9)
    # the local HDA saw no encounter: it equals the global one
    np.testing.assert_allclose(sim.built.groups["hda_local"].states["act"], a, atol=1e-12)


def test_closed_loop_decodes_to_zero(root, tmp_path):
    square = [(0.5, 0.5), (2.0, 0.5), (2.0, 2.0), (0.5, 2.0), (0.5, 0.5)]
    sim, true = run_track(root, tmp_path, square)
    a = sim.built.groups["hda_global"].states["act"]
    assert np.abs(true).max() < 1e-9
    assert np.abs(decode(a)).max() < 1e-9
    # a_j = L + D cos(...): with D = 0 every cell holds the path length (6 m)
    np.testing.assert_allclose(a, 6.0, rtol=1e-9)


def test_encounter_onset_resets_the_local_hda_only(root, tmp_path):
    track = tmp_path / "track.csv"
    ticks = write_track(track, [(0.5, 0.5), (2.5, 0.5)])
    extra = """stimuli:
  - {group: encounter_start, mode: clamp, values: 1.0, from_tick: 200, to_tick: 200}
  - {group: encounter_start, mode: clamp, values: 0.0, from_tick: 201}
"""
    sim = Simulator(build(neurosim.loads(system(root, track, extra))))
    sim.run(ticks + 5)
    g = decode(sim.built.groups["hda_global"].states["act"])
    loc = decode(sim.built.groups["hda_local"].states["act"])
    np.testing.assert_allclose(g, [2.0, 0.0], atol=1e-9)
    # encounter_start at tick 200 -> onset cell at 202 (delay 1) -> hda_local reset at 203. A
    # move reaches the HDA two ticks after the module made it (module -> odometry_code ->
    # hda), so the reset at 203 keeps the move of tick 201 on: x(end) - x(200), with
    # x(k) = 0.5 + 0.005 k
    expected = 2.5 - (0.5 + 0.15 * DT * 200)
    assert loc[0] == pytest.approx(expected, abs=1e-9)
    assert abs(loc[1]) < 1e-9
