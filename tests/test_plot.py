"""``neurosim plot``: the engine's generic kinds (time, space), the CLI and the option parsing."""

import sys

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from neurosim import plot as P  # noqa: E402
from neurosim.cli import main  # noqa: E402
from neurosim.errors import ConfigError  # noqa: E402
from neurosim.record import Recorder, Series  # noqa: E402
from neurosim.trace import Trace  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(autouse=True)
def _no_figures_left():
    yield
    # The plot code never uses pyplot: nothing may be left open in its figure manager.
    assert plt.get_fignums() == []
    plt.close("all")


@pytest.fixture(scope="module")
def ring(tmp_path_factory, request):
    """A trace of the winner-take-all ring example (300 ticks, groups ring, pool, input)."""
    root = request.config.rootpath
    out = tmp_path_factory.mktemp("ring") / "wta_ring.h5"
    assert main(["run", str(root / "systems/examples/wta_ring.yaml"), "-o", str(out),
                 "--quiet"]) == 0
    return out


def assert_png(path, min_bytes=5000):
    assert path.is_file()
    data = path.read_bytes()
    assert data[:8] == PNG
    assert len(data) > min_bytes


# --------------------------------------------------------------------------- CLI, time


def test_time_plot_of_a_group(ring, tmp_path, capsys):
    png = tmp_path / "ring_time.png"
    assert main(["plot", str(ring), "--kind", "time", "--groups", "ring", "-o", str(png)]) == 0
    assert_png(png)
    assert capsys.readouterr().out.strip() == str(png)


def test_default_output_is_next_to_the_trace(ring, capsys):
    expected = ring.with_name("wta_ring_time.png")
    assert main(["plot", str(ring), "--kind", "time"]) == 0  # every group
    assert capsys.readouterr().out.strip() == str(expected)
    assert_png(expected)


@pytest.mark.parametrize("groups, extra", [
    (["ring", "pool"], ["--cells"]),
    (["ring"], ["--cells", "6", "7", "17"]),
    (["ring", "pool", "input"], ["--ticks", "0:120"]),
    (["ring"], ["--ticks", "10::2", "--state", "vm"]),
])
def test_time_plot_variants(ring, tmp_path, groups, extra):
    png = tmp_path / "t.png"
    assert main(["plot", str(ring), "--kind", "time", "--groups", *groups, "-o", str(png),
                 *extra]) == 0
    assert_png(png)


def test_svg_output(ring, tmp_path):
    out = tmp_path / "ring.svg"
    assert main(["plot", str(ring), "--kind", "space", "--groups", "ring", "-o", str(out)]) == 0
    assert out.read_text().lstrip().startswith("<?xml")


def test_time_plot_data(ring):
    with Trace(ring) as tr:
        act = tr.group("ring", "act")
        t = tr.time
        fig = P.figure(tr, "time", groups=["ring"])
        ax = fig.axes[0]
        mean = ax.lines[0]
        np.testing.assert_allclose(mean.get_xdata(), t)
        np.testing.assert_allclose(mean.get_ydata(), act.mean(axis=1), rtol=1e-6)
        assert ax.get_ylabel() == "ring\nact"
        assert fig.axes[-1].get_xlabel() == "time (s)"

        fig = P.figure(tr, "time", groups=["ring"], cells=[3, 7], ticks="50:100")
        lines = fig.axes[0].lines
        assert [ln.get_label() for ln in lines] == ["cell 3", "cell 7"]
        np.testing.assert_allclose(lines[1].get_ydata(), act[50:100, 7])

        fig = P.figure(tr, "time", groups=["ring"], cells=[])
        img = fig.axes[0].images[0].get_array()
        assert img.shape == (24, len(t))  # cell x time
        np.testing.assert_allclose(img, act.T)


def test_episode_starts_are_drawn(tmp_path):
    path = tmp_path / "ep.h5"
    x = np.zeros(3)
    with Recorder(path, {"system_name": "ep"}, [Series("groups/g/act", x, attrs={
            "shape": [3, 1]})], dt=0.1, background=False) as rec:
        for tick in range(30):
            x[:] = tick
            rec.record(tick)
        rec.episode(0, 0, 9, "goal")
        rec.episode(1, 10, 19, "goal")
        rec.episode(2, 20, 29, "timeout")
        rec.close({"status": "complete"})
    fig = P.figure(path, "time")
    starts = [ln.get_xdata()[0] for ln in fig.axes[0].lines if ln.get_linestyle() == "--"]
    assert starts == pytest.approx([1.0, 2.0])


# --------------------------------------------------------------------------- space


def test_space_plot_at_a_tick(ring, tmp_path):
    png = tmp_path / "space.png"
    assert main(["plot", str(ring), "--kind", "space", "--groups", "ring", "--tick", "150",
                 "-o", str(png)]) == 0
    assert_png(png)
    with Trace(ring) as tr:
        fig = P.figure(tr, "space", groups=["ring"], tick=150)
        img = fig.axes[0].images[0].get_array()
        assert img.shape == (1, 24)  # (height, width)
        np.testing.assert_allclose(img[0], tr.group("ring", "act")[150])
        assert "tick 150" in fig.get_suptitle()


def test_space_plot_averaged(ring, tmp_path):
    png = tmp_path / "space_avg.png"
    assert main(["plot", str(ring), "--kind", "space", "--ticks", "100:300", "-o",
                 str(png)]) == 0
    assert_png(png)
    with Trace(ring) as tr:
        fig = P.figure(tr, "space", groups=["ring", "pool"], ticks="100:300")
        ring_img = fig.axes[0].images[0].get_array()
        np.testing.assert_allclose(ring_img[0], tr.group("ring", "act")[100:300].mean(axis=0),
                                   rtol=1e-6)
        assert "mean over ticks 100\u2013299 (200 rows)" in fig.get_suptitle()


def test_space_plot_uses_the_lattice_shape(tmp_path):
    """A 4x3 lattice, row-major with (1, 1) top left: cell index = (y - 1) * W + x - 1."""
    path = tmp_path / "lattice.h5"
    x = np.arange(12, dtype=float)
    with Recorder(path, {}, [Series("groups/g/act", x, attrs={"shape": [4, 3]})],
                  background=False) as rec:
        rec.record(0)
        rec.close({"status": "complete"})
    fig = P.figure(path, "space")
    img = np.asarray(fig.axes[0].images[0].get_array())
    assert img.shape == (3, 4)
    assert img[0, 1] == 1 and img[1, 0] == 4  # x=2,y=1 -> 1; x=1,y=2 -> 4
    assert fig.axes[0].images[0].get_extent() == [0.5, 4.5, 3.5, 0.5]


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize("argv, message", [
    (["--kind", "tim"], "unknown plot kind 'tim' (did you mean 'time'?)"),
    (["--kind", "bogus"], "known: "),
    (["--kind", "time", "--groups", "nope"], "no group 'nope' in the trace (recorded: "
                                             "input, pool, ring)"),
    (["--kind", "space", "--groups", "ring", "--state", "xyz"], "no state of group 'ring'"),
    (["--kind", "time", "--ticks", "a:b"], "--ticks"),
    (["--kind", "time", "--ticks", "5000:6000"], "no recorded tick in '5000:6000'"),
    (["--kind", "time", "--groups", "ring", "--cells", "30"], "cells 0..23"),
    (["--kind", "space", "--tick", "999"], "tick 999 was not recorded"),
    (["--kind", "space", "--tick", "3", "--ticks", "0:10"], "not both"),
    (["--kind", "time", "-o", "x.nope"], "the suffix must be one of"),
])
def test_bad_input_is_exit_2_with_one_message(ring, tmp_path, capsys, argv, message):
    if "-o" not in argv:
        argv = [*argv, "-o", str(tmp_path / "x.png")]
    assert main(["plot", str(ring), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_unknown_kind_lists_the_kinds(ring, capsys):
    assert main(["plot", str(ring), "--kind", "nope"]) == 2
    known = capsys.readouterr().err.strip().split("known: ")[1].split(", ")
    # the plot command loads the installed plugins (their kinds and options); kinds this
    # file registers itself are named test.*
    assert {"space", "time", "density", "trajectory"} <= set(known)
    assert all(k.startswith("test.") for k in set(known) - {"space", "time", "density",
                                                            "trajectory"})


def test_missing_trace_is_exit_2(tmp_path, capsys):
    assert main(["plot", str(tmp_path / "none.h5"), "--kind", "time"]) == 2
    assert "no such trace file" in capsys.readouterr().err


def test_matplotlib_missing_says_how_to_install(ring, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    assert main(["plot", str(ring), "--kind", "time"]) == 2
    assert "pip install 'neurosim[plot]'" in capsys.readouterr().err


def test_missing_plugin_does_not_stop_generic_kinds(tmp_path, capsys):
    path = tmp_path / "plugged.h5"
    x = np.ones(2)
    yaml_text = "neurosim: 1\nname: plugged\nplugins: [no_such_plugin_xyz]\n"
    with Recorder(path, {"system_yaml": yaml_text, "system_name": "plugged"},
                  [Series("groups/g/act", x, attrs={"shape": [2, 1]})],
                  background=False) as rec:
        for tick in range(5):
            rec.record(tick)
        rec.close({"status": "complete"})
    with Trace(path) as tr:
        assert "no_such_plugin_xyz" in P.load_trace_plugins(tr)
    assert main(["plot", str(path), "--kind", "time", "-o", str(tmp_path / "a.png")]) == 0
    assert main(["plot", str(path), "--kind", "fancy"]) == 2
    assert "plugin 'no_such_plugin_xyz'" in capsys.readouterr().err


def test_a_kind_takes_only_its_own_options(ring, tmp_path, capsys):
    assert main(["plot", str(ring), "--kind", "time", "--tick", "5", "-o",
                 str(tmp_path / "x.png")]) == 2
    assert ("plot kind 'time' takes no --tick (its options: --groups, --state, --ticks, "
            "--cells, --vmin, --vmax)") in capsys.readouterr().err
    with pytest.raises(ConfigError, match="plot kind 'space' takes no --cells"):
        P.figure(ring, "space", cells=[1])


def _max_plot(trace, args):
    fig = P.new_figure((3.0, 2.0))
    ax = fig.add_subplot()
    ax.plot(trace.group(args.groups[0], "act").max(axis=1) * args.test_scale)
    return fig


def test_a_registered_kind_brings_its_options(ring, tmp_path):
    if "test.max" not in P.PLOTS:
        P.plot_kind("test.max", P.plot_option("--groups", "groups to plot", nargs="+",
                                              metavar="GROUP"),
                    P.plot_option("--test-scale", "scale factor [2]", type=float,
                                  default=2.0))(_max_plot)
    assert [o.flag for o in P.kind_options("test.max")] == ["--groups", "--test-scale"]
    assert P.default_args().test_scale == 2.0
    with Trace(ring) as tr:
        peak = tr.group("ring", "act").max(axis=1)
        fig = P.figure(tr, "test.max", groups=["ring"])
        np.testing.assert_allclose(fig.axes[0].lines[0].get_ydata(), 2 * peak, rtol=1e-6)
    png = tmp_path / "max.png"  # the command line has the option too
    assert main(["plot", str(ring), "--kind", "test.max", "--groups", "ring", "--test-scale",
                 "0.5", "-o", str(png)]) == 0
    assert_png(png, min_bytes=1000)
    with pytest.raises(ConfigError, match="takes no --test-scale"):
        P.figure(ring, "time", test_scale=3.0)


def test_an_option_must_mean_the_same_for_every_kind():
    with pytest.raises(ValueError, match="declares --state with"):
        P.plot_kind("test.conflict", P.plot_option("--state", "state", default="vm"))(_max_plot)
    assert "test.conflict" not in P.PLOTS


def test_plot_kinds_are_registered():
    assert {"time", "space"} <= set(P.PLOTS.names())
    with pytest.raises(ConfigError, match="unknown plot kind"):
        P.PLOTS.get("nope")


def test_default_args_rejects_unknown_options():
    ns = P.default_args(groups=["a"])
    assert ns.groups == ["a"] and ns.state == "act" and ns.ticks is None
    with pytest.raises(TypeError, match="unknown plot option"):
        P.default_args(group="a")


# --------------------------------------------------------------------------- helpers


def test_parse_ticks():
    assert P.parse_ticks(None) is None
    assert P.parse_ticks("10:20") == slice(10, 20, None)
    assert P.parse_ticks(":20") == slice(None, 20, None)
    assert P.parse_ticks("5:") == slice(5, None, None)
    assert P.parse_ticks("0:100:5") == slice(0, 100, 5)
    for bad in ("5", "a:b", "1:2:3:4", "0:10:0"):
        with pytest.raises(ConfigError, match="--ticks"):
            P.parse_ticks(bad)


def test_select_episodes():
    avail = [0, 1, 2, 3, 4]
    assert P.select_episodes(None, avail) == avail
    assert P.select_episodes("1:3", avail) == [1, 2]
    assert P.select_episodes("3:", avail) == [3, 4]
    assert P.select_episodes(":2", avail) == [0, 1]
    assert P.select_episodes("-2:", avail) == [3, 4]
    assert P.select_episodes("4,0,4", avail) == [4, 0]
    assert P.select_episodes("-1", avail) == [4]
    for bad, msg in (("7", "no episode 7; the trace has episodes 0..4"), ("8:9", "no episode"),
                     ("x", "not a range"), ("1:2:3", "not a range")):
        with pytest.raises(ConfigError, match=msg):
            P.select_episodes(bad, avail)
    with pytest.raises(ConfigError, match="no episodes"):
        P.select_episodes(None, [])


def test_episode_rows_split_by_inclusive_ends():
    ticks = np.array([0, 2, 4, 6, 8, 10, 12, 14])
    episodes = [{"index": 0, "start_tick": 0, "end_tick": 4},    # rows 0, 2, 4
                {"index": 1, "start_tick": 5, "end_tick": 5},    # no recorded row
                {"index": 2, "start_tick": 6, "end_tick": 9}]    # rows 6, 8; 10.. running
    rows = P.episode_rows(ticks, episodes)
    assert [(i, ticks[s].tolist()) for i, s in rows] == [
        (0, [0, 2, 4]), (1, []), (2, [6, 8]), (3, [10, 12, 14])]
    assert P.episode_rows(ticks, []) == [(0, slice(0, 8))]
    assert P.episode_rows(ticks[:0], []) == []
