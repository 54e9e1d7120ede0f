"""``Trace.to_xarray()``, ``Trace.events_frame()``, ``Trace.episodes_frame()``: labelled views that
hold exactly the trace's own arrays."""

import numpy as np
import pytest

xr = pytest.importorskip("xarray")
pd = pytest.importorskip("pandas")

from neurosim.cli import main  # noqa: E402
from neurosim.export.frames import episode_of_ticks  # noqa: E402
from neurosim.trace import Trace  # noqa: E402

SETS = ("episodes.count=3", "episodes.timeout=4000",
        "processes.arena.module.params.arena.feeder_distance=1.2", "seed=3")


@pytest.fixture(scope="module")
def tr(request, tmp_path_factory):
    out = tmp_path_factory.mktemp("frames") / "ant.h5"
    args = [a for s in SETS for a in ("--set", s)]
    root = request.config.rootpath
    assert main(["run", str(root / "systems/synthant.yaml"), "-o", str(out), "--quiet",
                 *args]) == 0
    with Trace(out) as t:
        yield t


@pytest.fixture(scope="module")
def ds(tr):
    return tr.to_xarray()


def test_groups_are_the_trace_arrays_with_time_tick_and_cells(tr, ds):
    assert set(tr.groups) <= set(ds.data_vars)
    for g in tr.groups:
        np.testing.assert_array_equal(ds[g].values, tr.group(g))
        assert ds[g].dims == ("time", f"{g}_cell")
    np.testing.assert_array_equal(ds["time"].values, tr.time)
    np.testing.assert_array_equal(ds["tick"].values, tr.ticks)
    # IQR's 1-based row-major lattice: motor is 4 x 1 (a row), identity 1 x 24 (a column)
    np.testing.assert_array_equal(ds["motor_x"].values, np.arange(1, 5))
    np.testing.assert_array_equal(ds["motor_y"].values, np.ones(4))
    np.testing.assert_array_equal(ds["identity_x"].values, np.ones(24))
    np.testing.assert_array_equal(ds["identity_y"].values, np.arange(1, 25))


def test_time_selection_is_in_seconds(tr, ds):
    part = ds["motor"].sel(time=slice(10, 20))
    rows = (tr.time >= 10) & (tr.time <= 20)
    np.testing.assert_array_equal(part.values, tr.group("motor")[rows])
    np.testing.assert_array_equal(part["tick"].values, tr.ticks[rows])


def test_groupby_episode_splits_at_the_episode_ticks(tr, ds):
    means = ds["motor"].groupby("episode").mean()
    motor = tr.group("motor")
    for e in tr.episodes:
        rows = (tr.ticks >= e["start_tick"]) & (tr.ticks <= e["end_tick"])
        np.testing.assert_allclose(means.sel(episode=e["index"]).values, motor[rows].mean(0),
                                   rtol=1e-6)
    assert set(np.unique(ds["episode"].values)) == {e["index"] for e in tr.episodes}


def test_module_datasets_per_tick_and_per_run(tr, ds):
    np.testing.assert_array_equal(ds["arena.pose"].values, tr.module("arena", "pose"))
    lm = ds["arena.landmarks"]
    np.testing.assert_array_equal(lm.values, tr.module("arena", "landmarks"))
    assert lm.dims[0] == "run" and ds.sizes["run"] == tr.n_episodes
    ids = tr.dataset_attrs("modules/arena/landmarks")["landmark_ids"]
    assert list(lm[lm.dims[1]].values) == ids  # the axis is labelled by the landmark ids
    np.testing.assert_array_equal(lm.sel({lm.dims[1]: ids[2]}).values,
                                  tr.module("arena", "landmarks")[:, 2])


def test_a_tick_range_selects_rows(tr):
    part = tr.to_xarray(ticks=slice(100, 200))
    np.testing.assert_array_equal(part["tick"].values, np.arange(100, 200))
    np.testing.assert_array_equal(part["motor"].values, tr.group("motor", ticks=slice(100, 200)))


def test_events_frame_columns_are_the_payloads(tr):
    df = tr.events_frame()
    events = tr.events()
    assert list(df["tick"]) == [e["tick"] for e in events]
    assert list(df["kind"]) == [e["kind"] for e in events]
    np.testing.assert_allclose(df["time"], [e["tick"] * tr.dt for e in events])
    enc = tr.events_frame("encounter")
    want = tr.events("encounter")
    assert list(enc["label"]) == [e["payload"]["label"] for e in want]
    np.testing.assert_allclose(enc["x"], [e["payload"]["x"] for e in want])
    assert list(enc["payload"]) == [e["payload"] for e in want]
    assert set(tr.events_frame("no_such_kind").columns) >= {"tick", "kind", "payload"}


def test_episodes_frame(tr):
    df = tr.episodes_frame()
    eps = tr.episodes
    assert list(df.index) == [e["index"] for e in eps] and df.index.name == "episode"
    assert list(df["outcome"]) == [e["outcome"] for e in eps]
    np.testing.assert_allclose(df["duration"],
                               [(e["end_tick"] - e["start_tick"] + 1) * tr.dt for e in eps])
    np.testing.assert_allclose(df["start_time"], [e["start_tick"] * tr.dt for e in eps])


def test_episode_of_ticks_outside_every_episode_is_minus_one():
    eps = [{"index": 0, "start_tick": 0, "end_tick": 4},
           {"index": 1, "start_tick": 8, "end_tick": 9}]
    got = episode_of_ticks(np.array([0, 4, 5, 7, 8, 9, 10]), eps)
    np.testing.assert_array_equal(got, [0, 0, -1, -1, 1, 1, -1])
