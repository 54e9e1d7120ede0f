"""Experiment (c) protocol and running: the full and quick protocols, one seed's run."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from ..legs import experiment, run_leg
from .metrics import trace_metrics

#: the experiment's system file, ``systems/experiments/<NAME>.yaml`` (normative name)
NAME = "manipulation"
#: full protocol (docs/model.md §4.3): manipulation at run 22, restoration from 23, 25 runs
FULL = {"runs": 25, "remove_run": 22, "restore_run": 23}
#: shortened protocol for the test suite: 6 short runs, remove at 4, restore at 5
QUICK = {"runs": 6, "remove_run": 4, "restore_run": 5}
#: run lengths of the quick protocol (ticks): run 1 explores, the rest are memory guided
QUICK_TICKS = {"first_timeout": 3000, "timeout": 900}


def overrides(quick: bool = False) -> list[str]:
    """``--set`` overrides of the protocol (none for the full one)."""
    if not quick:
        return []
    q = QUICK
    manip = (f"[{{run: {q['remove_run']}, remove: [M1, M2]}}, "
             f"{{run: {q['restore_run']}, restore: [M1, M2]}}]")
    return [f"episodes.count={q['runs']}",
            f"episodes.first_timeout={QUICK_TICKS['first_timeout']}",
            f"episodes.timeout={QUICK_TICKS['timeout']}",
            f"processes.arena.module.params.manipulations={manip}"]


def run_seed(seed: int, outdir: str | Path, quick: bool = False, *,
             system: str | Path | None = None) -> dict[str, Any]:
    """Run the experiment for one seed and return its metrics.

    Parameters
    ----------
    seed : int
        System seed (noise, and the placement of N1..N3 and F1..F3).
    outdir : str or Path
        The trace goes to ``outdir/manipulation_s{seed}.h5``.
    quick : bool
        The shortened protocol (:data:`QUICK`: 6 runs of at most 100 s / 30 s, removal at run
        4, restoration at 5) for the test suite; its numbers mean nothing for the paper.
    system : str or Path, optional
        The system file; by default the shipped ``experiments/manipulation.yaml``
        (:func:`synthant.paper.legs.experiment`).

    Returns
    -------
    dict
        :func:`trace_metrics` plus ``quick`` and ``wall_s`` (run time).
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    out = outdir / f"manipulation_s{seed}.h5"
    proto = QUICK if quick else FULL
    t0 = time.perf_counter()
    run_leg(system or experiment(NAME), seed, out, overrides(quick))
    wall = time.perf_counter() - t0
    m = trace_metrics(out, proto["remove_run"], proto["restore_run"])
    m.update(quick=bool(quick), wall_s=wall)
    return m
