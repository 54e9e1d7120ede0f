"""Experiment (b) figure: Fig. 7, median con(t) with its IQR per θ."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .acceptance import curves, nan_median, t_eps_values
from .metrics import EPS
from .protocol import CASES, READINGS, THETAS, condition_key


def figures(per_seed: list[dict[str, Any]], outdir: str | Path) -> list[Path]:
    """Fig. 7: median con(t) with its IQR per θ, one panel per reading × case."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    t = np.asarray(per_seed[0]["curve_t"], dtype=float) if per_seed else np.zeros(1)
    fig, axes = plt.subplots(len(READINGS), len(CASES), figsize=(10, 7), sharex=True,
                             sharey=True, squeeze=False)
    colours = dict(zip(THETAS, ("tab:blue", "tab:orange", "tab:green"), strict=True))
    for i, reading in enumerate(READINGS):
        for j, case in enumerate(CASES):
            ax = axes[i][j]
            for th in THETAS:
                key = condition_key(case, reading, th)
                c = curves(per_seed, key)
                if not c.size:
                    continue
                q1, med, q3 = np.percentile(c, [25, 50, 75], axis=0)
                tm = nan_median(t_eps_values(per_seed, key))
                ax.plot(t[: med.size], med, color=colours[th],
                        label=f"θ = {th:g} s (n = {len(c)}, median T_ε = {tm:.1f} s)")
                ax.fill_between(t[: med.size], q1, q3, color=colours[th], alpha=0.2, lw=0)
            ax.axhline(EPS, color="k", ls=":", lw=1)
            ax.set_title(f"{case.replace('_', '-')} case, θ as {reading}")
            ax.set_ylim(0.0, 1.0)
            ax.legend(fontsize=7, loc="lower right")
            if i == len(READINGS) - 1:
                ax.set_xlabel("time from search onset (s)")
            if j == 0:
                ax.set_ylabel("con(t), median and IQR")
    fig.suptitle(f"Confidence recovery versus search intensity θ ({len(per_seed)} seeds)")
    fig.tight_layout()
    path = out / "fig7_confidence_recovery.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return [path]
