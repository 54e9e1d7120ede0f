"""Experiment (c) (docs/model.md §4.3): metric functions on hand-built inputs, the criteria on
constructed per-seed lists, the arena-C layout fixes, and one quick pipeline run."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from synthant.layouts import ArenaCLayout, build_layout, point_polygon_distance
from synthant.paper import legs
from synthant.paper import manipulation as m

from neurosim.trace import Trace

DT = 1.0 / 30.0


# --------------------------------------------------------------------------- metrics


def test_straight_path_has_straightness_one_and_detours_less():
    nest, feeder = np.array([2.8, 0.6]), np.array([0.2, 0.6])
    line = np.linspace(nest, feeder, 101)
    assert m.straightness(line, 2.6) == pytest.approx(1.0)
    # a detour through (1.5, 1.1): two legs of hypot(1.3, 0.5) each
    detour = np.array([nest, [1.5, 1.1], feeder])
    assert m.straightness(detour, 2.6) == pytest.approx(2.6 / (2 * math.hypot(1.3, 0.5)))
    assert math.isnan(m.straightness(np.array([[1.0, 1.0]]), 2.6))


def test_leave_index_is_first_pose_outside_the_nest_disc():
    xy = np.array([[2.8, 0.6], [2.75, 0.6], [2.71, 0.6], [2.69, 0.6], [2.5, 0.6]])
    assert m.leave_index(xy, (2.8, 0.6), 0.10) == 3  # 0.11 m from the centre
    assert m.leave_index(xy[:2], (2.8, 0.6), 0.10) == 1  # never left: the last pose


def test_roi_time_counts_poses_in_the_union_of_discs():
    centres = np.array([[1.4, 0.42], [1.6, 0.42]])
    # 10 poses far away, 6 within 0.35 m of M1 only, 4 within both, 5 far again
    track = np.array([[2.5, 1.1]] * 10 + [[1.1, 0.42]] * 6 + [[1.5, 0.6]] * 4 + [[0.3, 1.1]] * 5)
    assert m.roi_time(track, centres, 0.35, DT) == pytest.approx(10 * DT)
    assert m.roi_time(track, centres[:0], 0.35, DT) == 0.0


def test_baseline_and_normalised_trt_of_a_known_series():
    trt = [300.0] + [40.0] * 15 + [18.0, 20.0, 22.0, 18.0, 22.0] + [80.0, 50.0, 30.0, 20.0]
    base, sd = m.baseline_stats(trt, remove_run=22)
    assert base == pytest.approx(20.0)
    assert sd == pytest.approx(np.std([18, 20, 22, 18, 22], ddof=1))
    norm = m.normalised(trt, base)
    assert norm[21] == pytest.approx(4.0) and norm[24] == pytest.approx(1.0)
    # a short protocol never takes run 1 (exploration) into the baseline
    assert m.baseline_stats([300.0, 20.0, 30.0, 90.0], remove_run=4) == pytest.approx(
        (25.0, np.std([20, 30], ddof=1)))


def test_anchor_monotonicity():
    a = [{"x": -1.5, "y": 0.0, "cause": "start"}, {"x": -1.2, "y": 0.0, "cause": "propagate"},
         {"x": -0.9, "y": 0.0, "cause": "unreachable"}, {"x": -1.5, "y": 0.0, "cause": "reset"},
         {"x": -1.2, "y": 0.0, "cause": "propagate"}]
    assert m.anchors_monotone(a)  # everything after the reset does not count
    assert not m.anchors_monotone(a[:1])  # one anchor: no step towards the nest
    back = [a[0], {"x": -1.8, "y": 0.1, "cause": "propagate"}]
    assert not m.anchors_monotone(back)


def test_split_searches_groups_anchors_by_search():
    ev = [{"tick": 5, "kind": "search", "payload": {"phase": "start", "cause": "missing"}},
          {"tick": 5, "kind": "search_anchor", "payload": {"x": -1.0, "y": 0.0, "cause": "start"}},
          {"tick": 9, "kind": "search", "payload": {"phase": "end", "ended": "odour"}},
          {"tick": 20, "kind": "search", "payload": {"phase": "start", "cause": "low_confidence"}},
          {"tick": 20, "kind": "search_anchor", "payload": {"x": -0.5, "y": 0.0,
                                                             "cause": "start"}}]
    s = m.split_searches(ev)
    assert [x["cause"] for x in s] == ["missing", "low_confidence"]
    assert s[0]["end"] == "odour" and s[1]["end"] is None
    assert [len(x["anchors"]) for x in s] == [1, 1]


# --------------------------------------------------------------------------- criteria


def _record(trt22=80.0, trt23=50.0, trt25=20.0, roi21=5.0, roi22=20.0, roi23=9.0, roi25=5.0,
            monotone=True, closest=0.5, straight21=0.9):
    """A per-seed record of the full protocol with a flat baseline of 20 s (SD 1)."""
    trt = [300.0] + [20.0] * 15 + [19.0, 21.0, 19.0, 21.0, 20.0] + [trt22, trt23, 25.0, trt25]
    base, sd = m.baseline_stats(trt, 22)
    t_roi = [5.0] * 25
    t_roi[20], t_roi[21], t_roi[22], t_roi[24] = roi21, roi22, roi23, roi25
    straight = [0.9] * 25
    straight[20] = straight21
    return {"runs": 25, "remove_run": 22, "restore_run": 23, "nest_feeder": 2.6,
            "trt": trt, "baseline": base, "baseline_sd": sd, "norm_trt": m.normalised(trt, base),
            "t_roi": t_roi, "d_roi": [r / t for r, t in zip(t_roi, trt, strict=True)],
            "straightness": straight, "anchors_monotone": monotone, "closest_nest": closest,
            "outcomes": ["goal"] * 25, "seed": 0, "trace": "missing.h5"}


def test_criteria_hold_on_a_constructed_good_set():
    c = m.criteria([_record() for _ in range(10)])
    for k in ("c1", "c2", "c3", "c4", "c5", "c6t", "c7"):
        assert c[k]["holds"], k
    assert c["c1"]["value"] == pytest.approx(4.0)
    assert c["c4"]["trend_monotone"]
    # the statements name the protocol's runs (manipulation 22, restoration 23, last 25)
    assert c["c1"]["what"] == "TRT(22) / baseline >= 2 (rise at manipulation)"
    assert c["c2"]["what"] == "TRT(23) / TRT(22) < 1 (fall at restoration)"
    assert c["c4"]["what"].startswith("TRT(25) / TRT(23) < 1")
    assert all(v["what"].strip() for v in c.values())
    json.dumps(c)  # JSON-able


def test_criteria_fail_below_the_80_percent_share_or_in_the_median():
    # c1 holds in 7 of 10 seeds only (TRT22 at baseline in 3): below 80 %
    recs = [_record() for _ in range(7)] + [_record(trt22=20.0, trt23=15.0) for _ in range(3)]
    c = m.criteria(recs)
    assert c["c1"]["share"] == pytest.approx(0.7) and not c["c1"]["holds"]
    # c5: the search never came back within 0.4 D (1.04 m) of the nest
    c = m.criteria([_record(closest=1.5) for _ in range(5)])
    assert not c["c5"]["holds"] and c["c5_anchors"]["holds"]
    # c6t: run 23 spends less than 1.5 x run 21's ROI time
    c = m.criteria([_record(roi23=6.0) for _ in range(5)])
    assert not c["c6t_restored"]["holds"] and not c["c6t"]["holds"]
    # c7 and c4's median trend (24 above 23)
    c = m.criteria([_record(straight21=0.6) for _ in range(5)])
    assert not c["c7"]["holds"]
    c = m.criteria([_record(trt23=22.0) for _ in range(5)])
    assert not c["c4"]["trend_monotone"] and not c["c4"]["holds"]


# --------------------------------------------------------------------------- arena C


def test_arena_c_hues_sit_on_hue_channel_centres():
    lay = build_layout(ArenaCLayout(), np.random.default_rng(0))
    deg = np.rad2deg(lay.hues)
    np.testing.assert_allclose(deg, [30, 75, 120, 165, 210, 255, 300, 345])
    np.testing.assert_allclose(deg / 15.0, np.round(deg / 15.0), atol=1e-9)
    # 0 keeps the unsnapped default, (j + 1/2) 45 deg: channel boundaries
    raw = build_layout(ArenaCLayout(hue_channel_deg=0), np.random.default_rng(0))
    np.testing.assert_allclose(np.rad2deg(raw.hues), 22.5 + 45.0 * np.arange(8))


@pytest.mark.parametrize("seed", range(6))
def test_arena_c_landmarks_leave_no_channel_at_the_blocks(seed):
    p = ArenaCLayout()
    lay = build_layout(p, np.random.default_rng(seed))
    for q, r in zip(lay.positions, lay.radii, strict=True):
        gaps = [point_polygon_distance(q, o) - r for o in lay.obstacles]
        assert min(gaps) >= p.obstacle_clearance - 1e-12
    assert p.obstacle_clearance >= 0.07 + 2 * 0.08  # robot width + avoidance on both sides


# --------------------------------------------------------------------------- pipeline


def test_quick_pipeline_on_a_copied_system_file(tmp_path):
    # run_seed takes the system file as an argument: a copy of the shipped files, renamed
    systems = tmp_path / "systems"
    shutil.copytree(Path(legs.experiment("manipulation")).parents[1], systems,
                    ignore=shutil.ignore_patterns("*.py", "__pycache__"))
    system = systems / "experiments" / "manipulation.yaml"
    system.write_text(system.read_text().replace("name: manipulation\n", "name: my_copy\n"))
    rec = m.run_seed(1, tmp_path, quick=True, system=system)
    assert (tmp_path / "manipulation_s1.h5").exists()
    with Trace(rec["trace"]) as tr:
        assert tr.attrs["system_name"] == "my_copy"
    assert rec["runs"] == m.QUICK["runs"] and rec["remove_run"] == m.QUICK["remove_run"]
    assert len(rec["trt"]) == len(rec["t_roi"]) == len(rec["straightness"]) == rec["runs"]
    assert all(t is None or t >= 0 for t in rec["trt"])
    json.dumps(rec)
    c = m.criteria([rec])
    assert {"c1", "c2", "c3", "c4", "c5", "c6", "c6t", "c7"} <= set(c)
    paths = m.figures([rec], tmp_path / "fig")
    assert [p.name for p in paths] == ["manipulation_fig9_trt.png",
                                       "manipulation_fig8_density.png"]
    assert all(p.stat().st_size > 1000 for p in paths)
