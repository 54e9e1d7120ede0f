"""``neurosim export --format nwb``: the NWB file holds the trace's numbers, passes nwbinspector,
and is written in bounded memory."""

import json
import sys

import h5py
import numpy as np
import pytest

pynwb = pytest.importorskip("pynwb")
nwbinspector = pytest.importorskip("nwbinspector")

from neurosim.cli import main  # noqa: E402
from neurosim.trace import Trace  # noqa: E402


def _run(root, tmp, system, *sets):
    out = tmp / "run.h5"
    args = [a for s in sets for a in ("--set", s)]
    assert main(["run", str(root / system), "-o", str(out), "--quiet", *args]) == 0
    return out


@pytest.fixture(scope="module")
def ant(golden_tool, tmp_path_factory):
    """(trace, nwb) of the golden recipe's run (tools/update_golden.py: three runs, landmarks
    displaced from run 2 on, so encounters, manipulations, missing landmarks and a search),
    exported through the CLI (default -o)."""
    trace = golden_tool.run_recipe(tmp_path_factory.mktemp("nwb_ant"))
    assert main(["export", str(trace), "--format", "nwb"]) == 0
    return trace, trace.with_suffix(".nwb")


@pytest.fixture(scope="module")
def read(ant):
    trace, nwb = ant
    with Trace(trace) as tr, pynwb.NWBHDF5IO(str(nwb), "r") as io:
        yield tr, io.read()


def _bad(path):
    worst = {nwbinspector.Importance.ERROR, nwbinspector.Importance.PYNWB_VALIDATION,
             nwbinspector.Importance.CRITICAL}
    return [m for m in nwbinspector.inspect_nwbfile(nwbfile_path=str(path))
            if m is not None and m.importance in worst]


def test_nwbinspector_finds_no_critical_or_error_message(ant):
    assert _bad(ant[1]) == []


def _times(ts):
    if ts.timestamps is not None:
        return np.asarray(ts.timestamps[:])
    return ts.starting_time + np.arange(ts.data.shape[0]) / ts.rate


def test_group_states_read_back_as_the_trace(read):
    tr, f = read
    groups = f.processing["groups"]
    assert set(groups.data_interfaces) == {f"{g}_act" for g in tr.groups}
    for g in tr.groups:
        ts = groups[f"{g}_act"]
        np.testing.assert_array_equal(ts.data[:], tr.group(g))
        assert ts.unit == "a.u."
        attrs = tr.dataset_attrs(f"groups/{g}/act")
        assert str(attrs["shape"]) in ts.description and attrs["neuron_type"] in ts.description
        np.testing.assert_allclose(_times(ts), tr.time, rtol=0, atol=1e-9)


def test_pose_is_behaviour_in_metres_and_radians(read):
    tr, f = read
    pose = tr.module("arena", "pose")
    behavior = f.processing["behavior"]
    pos = behavior["Position"]["arena_position"]
    head = behavior["CompassDirection"]["arena_heading"]
    np.testing.assert_array_equal(pos.data[:], pose[:, :2])
    np.testing.assert_array_equal(head.data[:], pose[:, 2])
    assert (pos.unit, head.unit) == ("meters", "radians")
    assert "arena frame" in pos.reference_frame and "counter-clockwise" in head.reference_frame
    np.testing.assert_allclose(_times(pos), tr.time, rtol=0, atol=1e-9)
    # pose is written as behaviour only; the contextual layer's datasets stay generic
    assert "arena_pose" not in f.processing["modules"].data_interfaces
    np.testing.assert_array_equal(f.processing["modules"]["contextual_position"].data[:],
                                  tr.module("contextual", "position"))
    assert f.processing["modules"]["contextual_position"].unit == "meters"


def test_sites_and_landmarks_per_run(read):
    tr, f = read
    a = tr.dataset_attrs("modules/arena")
    sites = f.processing["behavior"]["sites"].to_dataframe()
    assert list(sites["label"]) == ["nest", "feeder"]
    np.testing.assert_array_equal(sites[["x", "y"]].to_numpy(), [a["nest"], a["feeder"]])
    lm = f.processing["behavior"]["landmarks"].to_dataframe()
    want = tr.module("arena", "landmarks")  # (E, L, 2)
    ids = tr.dataset_attrs("modules/arena/landmarks")["landmark_ids"]
    assert len(lm) == want.shape[0] * want.shape[1]
    for (e, label), row in lm.set_index(["episode", "label"]).iterrows():
        np.testing.assert_array_equal([row["x"], row["y"]], want[e, ids.index(label)])
    # the manipulation moved landmarks between runs, and the table shows it
    assert not np.array_equal(want[0], want[1], equal_nan=True)


def test_trials_are_the_episodes_with_the_modules_columns(read):
    tr, f = read
    trials = f.trials.to_dataframe()
    eps = tr.episodes
    assert list(trials["outcome"]) == [e["outcome"] for e in eps]
    np.testing.assert_allclose(trials["start_time"], [e["start_tick"] * tr.dt for e in eps])
    np.testing.assert_allclose(trials["stop_time"], [(e["end_tick"] + 1) * tr.dt for e in eps])
    rel = np.stack(trials["contextual_reliability"].to_numpy())
    np.testing.assert_array_equal(rel, tr.module("contextual", "reliability"))
    assert "arena_landmarks" not in trials  # written as the landmarks table instead
    goal_t = {e["episode"]: e["payload"]["t"] for e in tr.events("goal")}
    np.testing.assert_allclose(trials["resolution_time"], [goal_t.get(i, np.nan)
                                                           for i in range(len(eps))])
    started = {e["episode"] for e in tr.events("search") if e["payload"]["phase"] == "start"}
    assert list(trials["searched"]) == [i in started for i in range(len(eps))]
    assert trials["searched"].any()  # the recipe searches, so the column is tested both ways
    counts = [sum(e["episode"] == i for e in tr.events("encounter")) for i in range(len(eps))]
    assert list(trials["encounters"]) == counts


def test_events_tables_hold_the_payloads(read):
    tr, f = read
    kinds = {e["kind"] for e in tr.events()}
    assert set(f.events) == kinds
    for kind in kinds:
        want = tr.events(kind)
        df = f.events[kind].to_dataframe()
        assert list(df["tick"]) == [e["tick"] for e in want]
        assert list(df["episode"]) == [e["episode"] for e in want]
        np.testing.assert_allclose(df["timestamp"], [e["tick"] * tr.dt for e in want])
    enc = f.events["encounter"].to_dataframe()
    want = tr.events("encounter")
    np.testing.assert_array_equal(enc["payload_id"], [e["payload"]["id"] for e in want])
    assert list(enc["label"]) == [e["payload"]["label"] for e in want]
    np.testing.assert_allclose(enc["x"], [e["payload"]["x"] for e in want])
    # a null payload value is NaN in a number column
    np.testing.assert_array_equal(np.isnan(enc["d"].to_numpy(dtype=float)),
                                  [e["payload"]["d"] is None for e in want])
    # lists of numbers are array columns, mappings JSON text
    man = f.events["manipulation"].to_dataframe()
    np.testing.assert_allclose(np.stack(man["position"].to_numpy()),
                               [e["payload"]["position"] for e in tr.events("manipulation")])
    adaptive = f.events["adaptive_encounter"].to_dataframe()
    assert [json.loads(v) for v in adaptive["encounter_id"]] == [
        e["payload"]["encounter_id"] for e in tr.events("adaptive_encounter")]


def test_the_file_says_how_to_regenerate_it(read):
    tr, f = read
    assert f.source_script == tr.system_yaml
    assert ["neurosim", tr.attrs["neurosim_version"]] in [list(v) for v in f.was_generated_by]
    assert f.session_id == f"landmark_stability-seed{tr.attrs['seed']}"
    assert f"--seed {tr.attrs['seed']}" in f.notes
    assert f.session_start_time.isoformat() == tr.attrs["created"]


def test_connection_states_and_a_module_free_system(root, tmp_path):
    trace = _run(root, tmp_path, "systems/examples/hebbian_association.yaml")
    out = tmp_path / "h.nwb"
    assert main(["export", str(trace), "--format", "nwb", "-o", str(out)]) == 0
    assert _bad(out) == []
    with Trace(trace) as tr, pynwb.NWBHDF5IO(str(out), "r") as io:
        f = io.read()
        ts = f.processing["connections"]["association_weight"]
        np.testing.assert_array_equal(ts.data[:], tr._read("connections/association/weight"))
        assert "hebbian" in ts.description
        assert "behavior" not in f.processing and "modules" not in f.processing


def test_a_missing_pynwb_is_one_line_naming_the_extra(ant, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "pynwb", None)
    monkeypatch.setitem(sys.modules, "neurosim.export.nwb", None)
    assert main(["export", str(ant[0]), "--format", "nwb", "-o", "x.nwb"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "neurosim[nwb]" in err


def test_the_output_cannot_be_the_trace(ant, capsys):
    assert main(["export", str(ant[0]), "--format", "nwb", "-o", str(ant[0])]) == 2
    assert "overwrite the trace" in capsys.readouterr().err


def test_rows_are_streamed_a_bounded_block_at_a_time(tmp_path):
    from neurosim.export.chunks import DatasetRows

    class Counting:
        """An h5py dataset that records the rows of every read."""

        def __init__(self, ds):
            self.ds, self.shape, self.dtype, self.reads = ds, ds.shape, ds.dtype, []

        def __getitem__(self, sel):
            rows = sel[0] if isinstance(sel, tuple) else sel
            self.reads.append(len(range(*rows.indices(self.shape[0]))))
            return self.ds[sel]

    data = np.random.default_rng(0).random((50_000, 40)).astype(np.float32)
    with h5py.File(tmp_path / "d.h5", "w") as h:
        h["x"] = data
        src = Counting(h["x"])
        it = DatasetRows({"x": src}, "x", 45_000, buffer_mb=0.5, chunk_mb=0.125)
        got = np.concatenate([np.asarray(b.data) for b in it])
    np.testing.assert_array_equal(got, data[:45_000])  # only the complete rows
    assert max(src.reads) * 40 * 4 <= 0.5 * 2**20  # never more than one buffer read at once


def test_two_readers_of_one_dataset_survive_a_refresh(tmp_path):
    # in SWMR-read mode, refreshing a dataset while another handle of it is open makes that
    # handle read the first chunk in place of later ones; the readers hold no handle
    from neurosim.export.chunks import DatasetRows

    data = np.arange(3000.0).reshape(1000, 3)
    with h5py.File(tmp_path / "s.h5", "w", libver="latest") as h:
        ds = h.create_dataset("x", shape=(0, 3), maxshape=(None, 3), chunks=(100, 3),
                              dtype="f8")
        h.swmr_mode = True
        ds.resize((1000, 3))
        ds[:] = data
    with h5py.File(tmp_path / "s.h5", "r", swmr=True) as f:
        xy = DatasetRows(f, "x", 1000, (0, 1), buffer_mb=0.01, chunk_mb=0.001)
        heading = DatasetRows(f, "x", 1000, 2, buffer_mb=0.01, chunk_mb=0.001)
        f["x"].refresh()  # as Trace does whenever it reads or lists a dataset
        got_xy = np.concatenate([np.asarray(b.data) for b in xy])
        got_h = np.concatenate([np.asarray(b.data) for b in heading])
    np.testing.assert_array_equal(got_xy, data[:, :2])
    np.testing.assert_array_equal(got_h, data[:, 2])


def test_uneven_ticks_get_timestamps(tmp_path):
    from neurosim.export.chunks import clock

    with h5py.File(tmp_path / "t.h5", "w") as h:
        h["even"] = np.arange(10, 70, 3)
        h["uneven"] = np.array([0, 1, 2, 4, 5])
        assert clock(h["even"], 20, 0.5) == {"starting_time": 5.0, "rate": 1 / 1.5}
        assert clock(h["uneven"], 5, 0.5) is None
        assert clock(h["uneven"], 3, 0.5) == {"starting_time": 0.0, "rate": 2.0}


def test_a_trace_with_uneven_ticks_exports_with_shared_timestamps(tmp_path):
    from neurosim.export.nwb import export_nwb
    from neurosim.record import Recorder, Series

    a, b = np.zeros(3), np.zeros(2)
    ticks = [0, 1, 2, 4, 5, 9]
    with Recorder(tmp_path / "u.h5", {"system_name": "uneven", "seed": 1},
                  [Series("groups/a/act", a, attrs={"shape": [3, 1], "neuron_type": "x"}),
                   Series("groups/b/act", b, attrs={"shape": [2, 1], "neuron_type": "x"})],
                  dt=0.5) as rec:
        for t in ticks:
            a[:], b[:] = t, -t
            rec.record(t)
    out = export_nwb(tmp_path / "u.h5")
    with pynwb.NWBHDF5IO(str(out), "r") as io:
        g = io.read().processing["groups"]
        for name, sign in (("a_act", 1), ("b_act", -1)):
            assert g[name].rate is None
            np.testing.assert_array_equal(g[name].timestamps[:], np.array(ticks) * 0.5)
            np.testing.assert_array_equal(g[name].data[:, 0], sign * np.array(ticks))


def test_a_trace_without_rows_exports(tmp_path):
    from neurosim.export.nwb import export_nwb
    from neurosim.record import Recorder, Series

    with Recorder(tmp_path / "e.h5", {"system_name": "empty", "seed": 1},
                  [Series("groups/a/act", np.zeros(3), attrs={"shape": [3, 1]})], dt=0.5):
        pass
    with pynwb.NWBHDF5IO(str(export_nwb(tmp_path / "e.h5")), "r") as io:
        assert io.read().processing["groups"]["a_act"].data.shape == (0, 3)
