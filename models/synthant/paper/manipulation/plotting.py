"""Experiment (c) figures: Fig. 9 (normalised TRT per run) and Fig. 8 (density maps)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .acceptance import at_run, ratio
from .metrics import ARENA

DENSITY_BIN = 0.05  # m, docs/model.md §4.3 density maps
DENSITY_SIGMA = 0.10  # m


def median_seed(per_seed: Sequence[dict]) -> dict:
    """Return the seed whose TRT(remove) / baseline is nearest the median over seeds."""
    vals = []
    for r in per_seed:
        v = ratio(at_run(r, "trt", r["remove_run"]), r["baseline"] or math.nan)
        vals.append(v if math.isfinite(v) else math.inf)
    finite = [v for v in vals if math.isfinite(v)]
    if not finite:
        return per_seed[0]
    med = float(np.median(finite))
    return per_seed[int(np.argmin([abs(v - med) for v in vals]))]


def figure9(per_seed: Sequence[dict], path: Path) -> Path:
    """Normalised TRT per run: median and IQR over seeds, each seed faintly (log scale)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = max(r["runs"] for r in per_seed)
    runs = np.arange(1, n + 1)
    y = np.full((len(per_seed), n), np.nan)
    for i, r in enumerate(per_seed):
        v = np.array([np.nan if x is None else x for x in r["norm_trt"]], dtype=float)
        y[i, :len(v)] = v
    fig, ax = plt.subplots(figsize=(7.5, 4.0))
    for row in y:
        ax.plot(runs, row, color="0.6", lw=0.6, alpha=0.35)
    with np.errstate(all="ignore"):
        q1, med, q3 = np.nanpercentile(y, [25, 50, 75], axis=0)
    ax.fill_between(runs, q1, q3, color="C0", alpha=0.3, lw=0, label="IQR over seeds")
    ax.plot(runs, med, "o-", color="C0", lw=1.8, ms=4, label="median")
    R, S = per_seed[0]["remove_run"], per_seed[0]["restore_run"]
    ax.axvline(R, color="C3", ls="--", lw=1.0, label=f"run {R}: M1, M2 removed")
    ax.axvline(S, color="C2", ls=":", lw=1.2, label=f"run {S}: restored")
    ax.axhline(1.0, color="k", lw=0.6)
    ax.set_yscale("log")
    ax.set_xlabel("run")
    ax.set_ylabel("TRT / mean(TRT of the baseline runs)")
    ax.set_title(f"Normalised task resolution time ({len(per_seed)} seeds)")
    ax.set_xticks(runs[::2] if n > 12 else runs)
    ax.legend(fontsize="small", frameon=False, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def figure8(rec: dict, path: Path) -> Path:
    """Density maps of four runs of one seed (0.05 m bins, σ = 0.1 m, unit sum)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from neurosim.trace import Trace

    from ...plots import ArenaGeometry, density_grid, draw_arena, episode_paths

    R, S, last = rec["remove_run"], rec["restore_run"], rec["runs"]
    chosen = [R - 1, R, S, last]
    with Trace(rec["trace"]) as tr:
        geom = ArenaGeometry.from_attrs(tr.dataset_attrs(f"modules/{ARENA}"))
        episodes = tr.episodes
        paths = episode_paths(tr.ticks, tr.module(ARENA, "pose"), episodes)
        lms = tr.module(ARENA, "landmarks") if "landmarks" in tr.modules[ARENA] else None
    w, h = geom.size
    bins = round(max(w, h) / DENSITY_BIN)
    fig, axes = plt.subplots(len(chosen), 1, figsize=(7.0, 2.6 * len(chosen)))
    for ax, run in zip(np.atleast_1d(axes), chosen, strict=True):
        p = paths.get(run - 1)
        if p is None or not len(p):
            ax.set_visible(False)
            continue
        dens, xe, ye = density_grid(p[:, :2], geom.size, bins=bins, sigma=DENSITY_SIGMA)
        # unit sum (docs/model.md §4.3) rather than the plot kind's density in 1/m^2
        mass = dens * (xe[1] - xe[0]) * (ye[1] - ye[0])
        im = ax.imshow(mass.T, origin="lower", extent=(xe[0], xe[-1], ye[0], ye[-1]),
                       cmap="magma", interpolation="nearest", zorder=1)
        landmarks = lms[run - 1] if lms is not None and run - 1 < len(lms) else None
        draw_arena(ax, geom, landmarks, on_image=True)
        trt = at_run(rec, "trt", run)
        ax.set_title(f"run {run}: TRT {trt:.1f} s, {rec['outcomes'][run - 1]}", fontsize="small")
        fig.colorbar(im, ax=ax, label="share per bin", shrink=0.85, pad=0.02)
    fig.suptitle(f"Occupancy, seed {rec['seed']} ({DENSITY_BIN * 100:g} cm bins, "
                 f"\u03c3 = {DENSITY_SIGMA * 100:g} cm)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def figures(per_seed: Sequence[dict], outdir: str | Path) -> list[Path]:
    """Write Fig. 9 (all seeds) and Fig. 8 (the median-ish seed's trace) into ``outdir``.

    Fig. 8 needs that seed's trace (``trace`` in its record); it is left out if the file is
    gone.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    recs = list(per_seed)
    if not recs:
        return []
    paths = [figure9(recs, outdir / "manipulation_fig9_trt.png")]
    rec = median_seed(recs)
    if Path(rec["trace"]).exists():
        paths.append(figure8(rec, outdir / "manipulation_fig8_density.png"))
    return paths
