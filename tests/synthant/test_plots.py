"""synthant plot kinds (trajectory, density) on small hand-written arena traces."""

import json
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from neurosim import plot as P  # noqa: E402
from neurosim.cli import main  # noqa: E402
from neurosim.record import EpisodeSeries, Recorder, Series  # noqa: E402
from neurosim.trace import Trace  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"
W, H = 3.0, 1.2
IDS = ["A", "B", "C"]
LAYOUT = np.array([[1.0, 0.9], [2.0, 0.3], [2.5, 0.9]])
OBSTACLE = [[1.4, 0.0], [1.6, 0.0], [1.6, 0.45], [1.4, 0.45]]
# (first tick, last tick, outcome) of each episode; rows are recorded every 2nd tick
EPISODES = [(0, 39, "goal"), (40, 69, "timeout"), (70, 99, "goal")]
YAML = "neurosim: 1\nname: synthetic_ant\nplugins: [synthant]\n"


def arena_attrs(ids=IDS, layout=LAYOUT, obstacles=(OBSTACLE,)):
    """What ``Arena.trace_attrs`` writes (empty lists go in as JSON text, like there)."""
    return {
        "module_type": "synthant.arena",
        "size": [W, H],
        "nest": [2.8, 0.6], "nest_radius": 0.1,
        "feeder": [0.2, 0.6], "feeder_radius": 0.05,
        "landmark_ids": list(ids),
        "landmark_positions": np.asarray(layout).tolist(),
        "landmark_radius": [0.04] * len(ids),
        "landmark_hue_deg": [30.0 + 100 * j for j in range(len(ids))],
        "obstacles": json.dumps([list(map(list, o)) for o in obstacles]),
        "robot_radius": 0.035,
    }


def pose_at(episode, k):
    """Episode e runs along y = 0.2 + 0.4 e, so every row shows which episode it belongs to."""
    return [2.8 - 0.05 * k, 0.2 + 0.4 * episode, 0.0]


def write_trace(path, ids=IDS, layout=LAYOUT, obstacles=(OBSTACLE,), every=2):
    pose = np.zeros(3)
    L = len(ids)
    with Recorder(path, {"system_name": "synthetic_ant", "system_yaml": YAML,
                         "record_every": every},
                  [Series("modules/arena/pose", pose, dtype="float64")],
                  # (an empty (0, 2) per-episode series cannot be recorded: h5py refuses
                  # zero-sized chunks, so a landmark-free trace has no "landmarks")
                  [EpisodeSeries("modules/arena/landmarks", (L, 2))] if L else [],
                  group_attrs={"modules/arena": arena_attrs(ids, layout, obstacles)},
                  dt=1 / 30, background=False) as rec:
        for e, (start, end, outcome) in enumerate(EPISODES):
            for k, tick in enumerate(range(start, end + 1)):
                if tick % every == 0:
                    pose[:] = pose_at(e, k)
                    rec.record(tick)
            marks = np.asarray(layout, dtype=float).reshape(L, 2).copy()
            if e == 2 and L:
                marks[1] = np.nan  # B removed in the last episode
            rec.episode(e, start, end, outcome, {"modules/arena/landmarks": marks} if L else {})
        rec.close({"status": "complete"})
    return path


@pytest.fixture
def ant(tmp_path):
    return write_trace(tmp_path / "ant.h5")


@pytest.fixture(autouse=True)
def _no_figures_left():
    yield
    assert plt.get_fignums() == []  # figures are made without pyplot
    plt.close("all")


def assert_png(path, min_bytes=5000):
    data = path.read_bytes()
    assert data[:8] == PNG and len(data) > min_bytes


# --------------------------------------------------------------------------- CLI


@pytest.mark.parametrize("kind, extra", [
    ("trajectory", []), ("trajectory", ["--episodes", "1:3"]),
    ("trajectory", ["--episodes", "0,2", "--color", "time"]),
    ("density", []), ("density", ["--episodes", "2", "--sigma", "0", "--bins", "30"]),
])
def test_kinds_render(ant, tmp_path, capsys, kind, extra):
    png = tmp_path / f"{kind}.png"
    assert main(["plot", str(ant), "--kind", kind, "-o", str(png), *extra]) == 0
    assert capsys.readouterr().out.strip() == str(png)
    assert_png(png)


def test_default_output_name(ant, capsys):
    assert main(["plot", str(ant), "--kind", "trajectory"]) == 0
    out = ant.with_name("ant_trajectory.png")
    assert capsys.readouterr().out.strip() == str(out)
    assert_png(out)


@pytest.mark.parametrize("extra, message", [
    (["--episodes", "7"], "no episode 7; the trace has episodes 0..2"),
    (["--module", "body"], "no module 'body' in the trace (recorded: arena)"),
    (["--sigma", "-1"], "--sigma must be >= 0"),
    (["--bins", "0"], "--bins must be at least 1"),
])
def test_bad_options_are_exit_2(ant, capsys, extra, message):
    kind = "density" if extra[0] in ("--sigma", "--bins") else "trajectory"
    assert main(["plot", str(ant), "--kind", kind, *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_an_option_of_another_kind_is_exit_2(ant, capsys):
    assert main(["plot", str(ant), "--kind", "trajectory", "--sigma", "0.1"]) == 2
    err = capsys.readouterr().err
    assert "plot kind 'trajectory' takes no --sigma (its options: --episodes, --module, " \
           "--color)" in err


def test_plot_help_lists_the_plugin_options_and_only_plot_loads_plugins():
    # in a fresh interpreter: building the command line imports no plugin; `plot --help` does
    code = ("import sys; from neurosim.cli import parser; ap = parser(); "
            "print('synthant' in sys.modules); ap.parse_args(['plot', '--help'])")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    first, help_text = done.stdout.split("\n", 1)
    assert first == "False"
    assert "plot kind: density, space, time, trajectory" in " ".join(help_text.split())
    for option in ("--episodes", "--module", "--color", "--sigma", "--bins"):
        assert option in help_text
    assert "trajectory, density plots:" in help_text and "density plots:" in help_text


def test_trace_without_arena_is_exit_2(tmp_path, capsys):
    path = tmp_path / "plain.h5"
    x = np.zeros(2)
    with Recorder(path, {"system_yaml": YAML}, [Series("groups/g/act", x)],
                  background=False) as rec:
        rec.record(0)
        rec.close({"status": "complete"})
    assert main(["plot", str(path), "--kind", "trajectory"]) == 2
    assert "no arena module in the trace" in capsys.readouterr().err


# --------------------------------------------------------------------------- figure content


def test_trajectory_draws_each_episode(ant):
    fig = P.figure(ant, "trajectory")
    ax = fig.axes[0]
    assert ax.get_aspect() == 1.0  # equal aspect: metres are metres
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x (m)", "y (m)")
    paths = [ln for ln in ax.lines if len(ln.get_xdata()) > 1]
    assert len(paths) == 3
    for e, ln in enumerate(paths):  # one path per episode, on its own line y = 0.2 + 0.4 e
        np.testing.assert_allclose(ln.get_ydata(), 0.2 + 0.4 * e)
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend[:3] == ["ep 0: goal, 1.3 s", "ep 1: timeout, 0.9 s", "ep 2: goal, 0.9 s"]
    assert "removed landmark" in legend  # B is removed in episode 2, the one shown
    labels = {t.get_text() for t in ax.texts}
    assert {"A", "B", "C", "nest", "feeder"} <= labels
    assert "episodes 0\u20132" in fig.get_suptitle()


def test_trajectory_episode_selection_and_time_colour(ant):
    fig = P.figure(ant, "trajectory", episodes="1:3", color="time")
    ax = fig.axes[0]
    collections = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert len(collections) == 2
    segs = collections[0].get_segments()
    np.testing.assert_allclose(np.concatenate(segs)[:, 1], 0.6)  # episode 1
    assert any("time in episode" in a.get_ylabel() for a in fig.axes[1:])


def test_trajectory_with_many_episodes_uses_a_colour_bar(tmp_path, monkeypatch):
    import synthant.plots.trajectory as SP

    monkeypatch.setattr(SP, "MAX_LEGEND", 2)
    fig = P.figure(write_trace(tmp_path / "many.h5"), "trajectory")
    assert any(a.get_ylabel() == "episode" for a in fig.axes[1:])
    assert fig.axes[0].get_legend() is None  # start/end marks go into a figure legend


def test_trajectory_without_landmarks_or_obstacles(tmp_path):
    path = write_trace(tmp_path / "bare.h5", ids=[], layout=np.zeros((0, 2)), obstacles=())
    fig = P.figure(path, "trajectory")
    assert len([ln for ln in fig.axes[0].lines if len(ln.get_xdata()) > 1]) == 3


def test_density_image_integrates_to_one(ant):
    fig = P.figure(ant, "density", sigma=0.05, bins=60)
    im = fig.axes[0].images[0]
    dens = np.asarray(im.get_array())
    x0, x1, y0, y1 = im.get_extent()
    assert (x0, x1, y0, y1) == (0.0, W, 0.0, H)
    ny, nx = dens.shape  # drawn transposed: rows are y
    assert (nx, ny) == (60, 24)
    assert dens.sum() * (W / nx) * (H / ny) == pytest.approx(1.0)
    assert fig.axes[0].get_aspect() == 1.0


# --------------------------------------------------------------------------- helpers


def test_episode_paths_split_by_the_episode_table(ant):
    from synthant.plots import episode_paths

    with Trace(ant) as tr:
        paths = episode_paths(tr.ticks, tr.module("arena", "pose"), tr.episodes)
    assert list(paths) == [0, 1, 2]
    assert [len(p) for p in paths.values()] == [20, 15, 15]
    for e, p in paths.items():
        np.testing.assert_allclose(p[:, 1], 0.2 + 0.4 * e)


def test_episode_paths_hand_made_ticks():
    from synthant.plots import episode_paths

    ticks = np.array([0, 3, 6, 9, 12, 15, 18])
    pose = np.column_stack([ticks, ticks, ticks]).astype(float)
    episodes = [{"index": 0, "start_tick": 0, "end_tick": 6},     # 0, 3, 6 (inclusive end)
                {"index": 1, "start_tick": 7, "end_tick": 8},     # nothing recorded
                {"index": 2, "start_tick": 9, "end_tick": 12}]    # 9, 12; 15, 18 still running
    got = {i: p[:, 0].tolist() for i, p in episode_paths(ticks, pose, episodes).items()}
    assert got == {0: [0, 3, 6], 2: [9, 12], 3: [15, 18]}
    # a pose series one row short of /ticks (a live trace) is cut, not misaligned
    got = episode_paths(ticks, pose[:-1], episodes)
    assert got[3][:, 0].tolist() == [15]


def test_density_grid_is_a_probability_density():
    from synthant.plots import density_grid

    rng = np.random.default_rng(0)
    xy = rng.uniform([0, 0], [W, H], size=(500, 2))
    xy[0] = [W, H]  # on the wall: counted in the edge bin
    for sigma in (0.0, 0.05, 0.3):
        dens, xe, ye = density_grid(xy, (W, H), bins=50, sigma=sigma)
        assert dens.shape == (50, 20)
        assert (xe[0], xe[-1], ye[0], ye[-1]) == (0.0, W, 0.0, H)
        assert np.all(dens >= 0)
        assert dens.sum() * np.diff(xe)[0] * np.diff(ye)[0] == pytest.approx(1.0)
    # a single point: the peak is at its bin, the mass is spread by sigma
    dens, xe, ye = density_grid(np.array([[1.0, 0.6]]), (W, H), bins=60, sigma=0.1)
    i, j = np.unravel_index(np.argmax(dens), dens.shape)
    assert xe[i] <= 1.0 < xe[i + 1] and ye[j] <= 0.6 < ye[j + 1]
    with pytest.raises(ValueError):
        density_grid(np.full((3, 2), np.nan), (W, H))


def test_geometry_from_recorded_attrs(ant):
    from synthant.plots import ArenaGeometry, arena_module

    with Trace(ant) as tr:
        name = arena_module(tr)
        geom = ArenaGeometry.from_attrs(tr.dataset_attrs(f"modules/{name}"))
    assert name == "arena"
    assert geom.size == (W, H) and geom.landmark_ids == IDS
    np.testing.assert_allclose(geom.landmark_positions, LAYOUT)
    assert len(geom.obstacles) == 1 and geom.obstacles[0].shape == (4, 2)
    np.testing.assert_allclose(geom.nest, [2.8, 0.6])
    assert geom.landmark_hue_deg is not None


def test_real_arena_run(tmp_path, capsys):
    """A short run of the arena module itself: its recorded attrs plot as they are."""
    system = tmp_path / "ant.yaml"
    system.write_text("""\
neurosim: 1
name: ant
seed: 2
plugins: [synthant]
processes:
  brain:
    groups:
      motor: {shape: [4, 1], neuron: {type: linear_threshold}}
  body:
    module:
      type: synthant.arena
      params:
        arena: {kind: C}
        manipulations: [{episode: 1, remove: [M1]}]
      inputs: {motor: motor}
stimuli:
  - {group: motor, mode: clamp, values: [0.8, 0, 0.3, 0.1]}
episodes: {count: 2, timeout: 60}
""")
    trace = tmp_path / "ant.h5"
    assert main(["run", str(system), "-o", str(trace), "--quiet"]) == 0
    for kind in ("trajectory", "density"):
        png = tmp_path / f"{kind}.png"
        assert main(["plot", str(trace), "--kind", kind, "-o", str(png)]) == 0
        assert_png(png)
    fig = P.figure(trace, "trajectory")
    assert {"M1", "N1", "F1", "nest", "feeder"} <= {t.get_text() for t in fig.axes[0].texts}
    assert len(fig.axes[0].patches) >= 1 + 3 + 2 + 8  # walls, blocks, nest/feeder, landmarks
