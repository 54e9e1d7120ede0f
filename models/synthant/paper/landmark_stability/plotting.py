"""Experiment (a) figures: Table I (CSV; beside the paper's), Fig. 6 surfaces and skewness, r."""

from __future__ import annotations

import csv
import math
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .acceptance import readout_value
from .metrics import episode_rows, readout
from .protocol import STABLE

if TYPE_CHECKING:
    from matplotlib.figure import Figure


#: the paper's Table I (landmark, Distance, Angle in degrees, r^seg, t^ret); its distance unit is
#: not stated, and its landmarks stood elsewhere than any seed's, so only the pattern compares
PAPER_TABLE1 = (
    (1, 5.1, 181.5, 0.019569, 10), (2, 2.5, 220.3, 0.09090, 5), (3, 3.3, 94.6, 0.03333, 3),
    (4, 1.1, 144.4, 0.04, 4), (5, 2.4, 124.6, 0.06666, 5), (6, 3.5, 91.0, 0.04348, 6),
    (7, 3.5, 55.9, 0.05263, 7), (8, 4.2, 64.1, 0.04762, 1), (9, 5.7, 44.1, 0.05263, 3),
    (10, 9.1, 35.2, 0.9, 9),
)


def _cell(v: Any, fmt: str) -> str:
    """Format ``v`` as a table cell: a dash for a missing or non-finite value."""
    return "—" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)


def table1_markdown(per_seed: list[dict[str, Any]], seed: int) -> str:
    """Return the paper's Table I beside readout C of ``seed``, and r over all seeds (markdown).

    Our Distance and Angle are the nest→feeder estimate V_L (m, degrees) as the paper's are
    (docs/model.md §4.1); our t_ret is the last run that met the landmark (runs 1-20, the
    paper's runs are not numbered the same way).
    """
    m = next(x for x in per_seed if x["seed"] == seed)
    ours = {row["id"]: row for row in m["readouts"]["C"]["table"]}
    lines = [f"Table I, the paper's and ours (readout C of seed {seed}, the median seed of "
             f"Fig. 6; {len(per_seed)} seeds for the last two columns)", "",
             "| landmark | paper: distance | angle | r | t_ret | ours: distance (m) | angle | r "
             "| t_ret | median r, all seeds | share of seeds with r < 0.3 |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for lm, dist, ang, r, t in PAPER_TABLE1:
        name = f"L{lm}"
        o = ours.get(name, {})
        rs = [x["r_final"][name] for x in per_seed if x["r_final"].get(name) is not None]
        low = sum(v < 0.3 for v in rs) / len(rs) if rs else math.nan
        med = float(np.median(rs)) if rs else None
        ours_cells = [_cell(o.get(k), fmt) for k, fmt in
                      (("distance", ".2f"), ("angle_deg", ".1f"), ("r", ".3g"), ("t_ret", ".0f"))]
        cells = [name, dist, ang, r, t, *ours_cells, _cell(med, ".3g"), _cell(low, ".0%")]
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    return "\n".join(lines) + "\n"


def table_rows(per_seed: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Table I for every seed and readout: seed, readout, id, Distance, Angle, r, t_ret."""
    rows = []
    for m in per_seed:
        for k in "ABC":
            for row in m["readouts"][k]["table"]:
                rows.append({"seed": m["seed"], "readout": k, **row})
    return rows


def figures(per_seed: list[dict[str, Any]], outdir: str | Path) -> list[Path]:
    """Table I (CSV, every seed), Fig. 6 surfaces A/B/C of the median seed, skewness per seed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    table = out / "table1.csv"
    rows = table_rows(per_seed)
    with open(table, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["seed", "readout", "id", "distance", "angle_deg", "r",
                                          "t_ret", "peak"], extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    paths.append(table)

    # Fig. 6: the surfaces of the seed whose readout-C skewness is the median one, recomputed
    # from its traces (the per-seed metrics stay small)
    sc = [readout_value(m, "C", "skew_peaks") for m in per_seed]
    done = [m for m, x in zip(per_seed, sc, strict=True) if math.isfinite(x)
            and all(Path(p).exists() for p in m.get("traces", []))]
    if done:
        m = sorted(done, key=lambda m: readout_value(m, "C", "skew_peaks"))[len(done) // 2]
        (out / "table1.md").write_text(table1_markdown(per_seed, m["seed"]))
        paths.append(out / "table1.md")
        legs = episode_rows([Path(p) for p in m["traces"]])
        fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), constrained_layout=True)
        for ax, k in zip(axes, "ABC", strict=True):
            rd = readout(legs, m["readouts"][k]["run"])
            if "density" not in rd:
                ax.set_axis_off()
                continue
            ax.imshow(rd["density"].T, origin="lower", aspect="auto", cmap="viridis",
                      extent=(0, 360, 0, float(rd["grid_distances"][-1])))
            ax.plot(rd["mode_angle_deg"], rd["mode_distance"], "r+", ms=10)
            ax.set_title(f"{k}: after run {rd['run']}, g1 = {rd['skew_peaks']:.2f}")
            ax.set_xlabel("angle to feeder (deg)")
            ax.set_ylabel("distance (m)")
        fig.suptitle(f"Fig. 6 — memory answer per landmark (seed {m['seed']})")
        paths.append(_save(fig, out / "fig6_surfaces.png"))

    fig, ax = plt.subplots(figsize=(5, 3.5), constrained_layout=True)
    data = [[readout_value(m, k, "skew_peaks") for m in per_seed] for k in "ABC"]
    data = [[x for x in col if math.isfinite(x)] for col in data]
    ax.boxplot(data, tick_labels=["A", "B", "C"])
    ax.axhline(8.0 / 3.0, ls=":", c="grey", lw=1)
    ax.set_ylabel("skewness g1 of peak heights")
    ax.set_title(f"Fig. 6 skewness over {len(per_seed)} seeds")
    paths.append(_save(fig, out / "fig6_skewness.png"))

    # r per landmark from the end of the training (0) through the test runs (1..n_test): the
    # seeds' training phases differ in length (10-20 runs), their test phases do not
    fig, ax = plt.subplots(figsize=(6, 3.5), constrained_layout=True)
    ids = per_seed[0]["landmark_ids"]
    n_test = per_seed[0]["n_test"]
    for j, name in enumerate(ids):
        curves = np.array([[np.nan if row[j] is None else row[j]
                            for row in m["r_per_run"][m["n_train"] - 1:]]
                           for m in per_seed if m["n_test"] == n_test], dtype=float)
        with warnings.catch_warnings():  # a landmark never met has no median: a gap
            warnings.simplefilter("ignore", RuntimeWarning)
            med = np.nanmedian(curves, axis=0)
        stable = name == STABLE
        ax.plot(np.arange(n_test + 1), med, lw=2.5 if stable else 1, c="C3" if stable else "C0",
                alpha=1 if stable else 0.5, label=name if stable else None)
    ax.set_xlabel("test run (0: end of training)")
    ax.set_ylabel("median r over seeds")
    ax.legend()
    ax.set_title("reliability per landmark (L1..L9 blue)")
    paths.append(_save(fig, out / "fig6_reliability.png"))
    return paths


def _save(fig: Figure, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
