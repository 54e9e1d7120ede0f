"""Experiment (a) analysis: readout, modes, skewness and criteria on known inputs."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from synthant.memory import AnswerGrid, MemoryParams, components_from, mixture_density
from synthant.paper import landmark_stability as ls
from synthant.paper.landmark_stability import plotting
from synthant.paper.stats import criterion, skewness

MP = MemoryParams()
GRID = AnswerGrid.from_params(MP)


def test_skewness_of_one_dominant_value_among_ten_is_8_over_3():
    assert skewness([1.0] + [0.0] * 9) == pytest.approx(8.0 / 3.0)
    assert skewness([0.3] * 10) == 0.0
    assert skewness([1.0, 2.0, 3.0]) == pytest.approx(0.0)


def test_criterion_needs_the_median_and_80_percent_of_seeds():
    ok = criterion([3, 3, 3, 3, 1], lambda x: x >= 2, "x >= 2")
    assert ok["holds"] and ok["share"] == 0.8 and ok["value"] == 3
    assert not criterion([3, 3, 3, 1, 1], lambda x: x >= 2, "x >= 2")["holds"]  # 60 %
    nan = criterion([3, 3, 3, 3, math.nan], lambda x: x >= 2, "x >= 2")
    assert nan["share"] == 0.8 and nan["n_seeds"] == 5  # NaN counts as a failure


def _density(vectors, rs):
    return mixture_density(components_from(vectors, rs, [1.0] * len(vectors), MP), GRID)


def test_count_modes_unimodal_bimodal_and_across_the_angle_wrap():
    assert ls.count_modes(_density([(1.0, 1.0)], [1.0])) == 1
    assert ls.count_modes(_density([(1.0, 1.0), (-1.0, -0.5)], [1.0, 1.0])) == 2
    # a component at angle ~0 straddles the grid's first and last angle rows: still one mode
    assert ls.count_modes(_density([(2.0, -0.001)], [1.0])) == 1


def _rows(goal, pos, r, t_ret, nest=(0.4, 0.5), feeder=(2.45, 1.93)):
    """Per-episode rows of one episode for the readout."""
    ids = [f"L{j + 1}" for j in range(len(r))]
    return {"ids": ids, "attrs": {"nest": list(nest), "feeder": list(feeder)}, "memory": MP,
            "goal": np.array([goal]), "pos": np.array([pos]), "r": np.array([r]),
            "t_ret": np.array([t_ret])}


def test_readout_adds_the_current_landmark_position_to_the_remembered_vector():
    nest, feeder = np.array([0.4, 0.5]), np.array([2.45, 1.93])
    true = feeder - nest
    # L1 stayed: its remembered L1 -> feeder plus nest -> L1 is exactly the true vector;
    # L2 was stored 0.5 m further east than it is now: its estimate is off by that much
    l1, l2 = np.array([1.0, 1.0]), np.array([1.5, 0.7])
    goal = [feeder - l1, feeder - (l2 + np.array([0.5, 0.0]))]
    rows = _rows(goal, [l1, l2], [1.0, 0.05], [4.0, 4.0])
    rd = ls.readout(rows, 1)
    t1, t2 = rd["table"]
    assert t1["distance"] == pytest.approx(np.hypot(*true))
    assert t1["angle_deg"] == pytest.approx(math.degrees(math.atan2(true[1], true[0])))
    assert t2["distance"] == pytest.approx(np.hypot(*(true - [0.5, 0.0])))
    # the reliable L1 dominates: the mode is at the true vector (to the grid step)
    assert rd["dominant"] == "L1" and rd["modes"] >= 1
    assert rd["angle_error_deg"] <= 1.0 and rd["distance_error"] <= 0.03
    # peak heights of one reliable and one unreliable landmark: two values, skewness 0
    assert rd["skew_peaks"] == pytest.approx(0.0, abs=1e-9)


def test_readout_skips_landmarks_without_a_remembered_vector():
    rows = _rows([[np.nan, np.nan], [1.0, 0.5]], [[1, 1], [1, 1]], [np.nan, 1.0],
                 [np.nan, 2.0])
    rd = ls.readout(rows, 1)
    assert rd["n_components"] == 1 and rd["table"][0]["distance"] is None


def _seed(r10, r_unstable, seen=True, err=(1.0, 0.01), modes=1, dom="L10",
          skews=(-1.0, 2.0, 2.6), drops=1.0):
    r = {f"L{j + 1}": v for j, v in enumerate(r_unstable)} | {"L10": r10}
    reads = {k: {"angle_error_deg": err[0], "distance_error": err[1], "modes": modes,
                 "dominant": dom, "skew_peaks": s, "skew_samples": 0.0, "skew_grid": 0.0}
             for k, s in zip("ABC", skews, strict=True)}
    return {"seed": 0, "landmark_ids": list(r), "r_final": r, "readouts": reads,
            "violation_drops": drops, "all_seen_in_training": seen, "n_train": 10}


def test_criteria_on_constructed_seeds():
    good = [_seed(0.95, [0.05] * 9) for _ in range(9)] + [_seed(0.5, [0.05] * 8 + [0.6])]
    c = ls.criteria(good)
    assert c["a1"]["holds"] and c["a1"]["share"] == 0.9
    assert c["a1_top"]["holds"]  # 9 of 10 seeds: L10 strictly highest
    assert c["a2"]["holds"] and c["a2_median"]["holds"] and c["a2_ratio"]["holds"]
    assert c["a3"]["holds"] and c["a4"]["holds"] and c["a5"]["holds"] and c["a6"]["holds"]
    # a tie with a never-violated unstable landmark at r = 1 fails a1_top (§10.3)
    tied = [_seed(1.0, [1.0] + [0.05] * 8) for _ in range(10)]
    assert not ls.criteria(tied)["a1_top"]["holds"]
    # a never-met landmark (r None) counts as r = 1: a2 fails
    unseen = [_seed(0.95, [None] + [0.05] * 8) for _ in range(10)]
    assert not ls.criteria(unseen)["a2"]["holds"]
    off = [_seed(0.95, [0.05] * 9, err=(20.0, 0.01), modes=2, skews=(2.0, 1.0, 0.5))] * 10
    c = ls.criteria(off)
    assert not c["a3"]["holds"] and not c["a4"]["holds"] and not c["a5"]["holds"]


def test_quick_reproduction_writes_results_and_figures(root, tmp_path):
    """tools/reproduce_paper.py end to end, the three experiments' shortened protocols."""
    out = tmp_path / "repro"
    cmd = [sys.executable, str(root / "tools/reproduce_paper.py"), "--quick", "--seeds", "1",
           "--workers", "0", "-q", "-o", str(out)]
    subprocess.run(cmd, check=True, cwd=root)
    res = json.loads((out / "results.json").read_text())
    assert res["errors"] == []
    names = {"a": {"a1", "a2", "a3", "a4", "a5", "a6"}, "b": {"b1", "b2"},
             "c": {"c1", "c2", "c3", "c4", "c5", "c6t", "c7"}}
    # the criteria table: below its header, up to the blank line before the failing seeds
    rows = (out / "results.md").read_text().split("\n\n")[0].splitlines()[2:]
    verdicts = {r.split("|")[1].strip(): r.split("|")[-2].strip() for r in rows}
    for exp, want in names.items():
        crit = res["experiments"][exp]["criteria"]
        assert {k.split("[")[0].split("_")[0] for k in crit} >= want
        for name, c in crit.items():
            # the table shows the JSON's verdict; one that holds holds in >= 80 % of the seeds
            assert verdicts[name] == {True: "yes", False: "no", None: "—"}[c["holds"]], name
            assert not (c["holds"] and c.get("share", 1.0) < 0.8), name
        for fig in res["experiments"][exp]["figures"]:
            assert (out / fig).stat().st_size > 0
    assert len(verdicts) == sum(len(e["criteria"]) for e in res["experiments"].values())
    seed = json.loads((out / "a" / "seed_1.json").read_text())
    assert seed["n_train"] == 3 and len(seed["run_seconds"]) == 5
    # a second call finds every seed done and only rewrites the results
    subprocess.run(cmd, check=True, cwd=root)
    assert json.loads((out / "results.json").read_text())["runs_this_call"] == 0


def test_table1_beside_the_papers():
    seeds = []
    for s, r_unstable in ((1, [0.05] * 9), (2, [0.5] + [0.01] * 8)):
        m = _seed(0.9, r_unstable)
        m["seed"] = s
        m["readouts"]["C"]["table"] = [
            {"id": f"L{j}", "distance": 2.0 + j / 10, "angle_deg": 30.0 + j, "r": m["r_final"][
                f"L{j}"], "t_ret": 20} for j in range(1, 11)]
        seeds.append(m)
    text = plotting.table1_markdown(seeds, 2)
    rows = [line.split(" | ") for line in text.splitlines() if line.startswith("| L")]
    assert [r[0] for r in rows] == [f"| L{j}" for j in range(1, 11)]
    l1, l10 = rows[0], rows[9]
    assert l1[1:5] == ["5.1", "181.5", "0.019569", "10"]  # the paper's
    assert l1[5:9] == ["2.10", "31.0", "0.5", "20"]  # seed 2's readout C
    assert l1[9:] == ["0.275", "50% |"]  # median of 0.05 and 0.5; one seed of two below 0.3
    assert l10[3] == "0.9" and l10[7] == "0.9" and l10[10] == "0% |"
