"""Experiment (c): the manipulation / restoration task (docs/model.md §4.3, Figs. 8-9, §10.2-10.3).

``run_seed`` runs ``systems/experiments/manipulation.yaml`` for one seed (25 runs nest ->
feeder in arena C; run 22 without the middle pair M1, M2, runs 23-25 with it restored) and
reduces the trace to per-seed metrics; ``criteria`` evaluates c1-c7 with the §4 rule
(:func:`synthant.paper.stats.criterion`); ``figures`` draws Fig. 9 (normalised TRT per run)
and Fig. 8 (density maps of runs 21, 22, 23, 25).

Definitions (decided here, the spec leaves them open)
-----------------------------------------------------
* **Leaving the nest** is the first recorded tick of a run at which the robot's centre is
  outside the nest disc (distance to the nest centre > ``nest_radius``, 0.10 m). A run starts
  at the nest centre, so this is the moment the robot has crossed the nest's rim; a robot
  that never leaves counts from its last tick (TRT 0 would hide a stuck run, so it cannot
  happen for a run that reached the feeder, which lies outside the nest).
* **TRT_k** = (end tick - leaving tick) x dt. A run that timed out (or stopped) has no feeder
  contact: its TRT is the time until it ended, a lower bound, and ``outcomes`` says so. A
  censored value can only make c1 harder to fail and the baseline larger; both are visible in
  the per-seed ``outcomes``.
* **Baseline** = mean(TRT_17..21), i.e. the five runs before the manipulation (runs
  ``remove_run - 5 .. remove_run - 1``, never run 1, the exploration run); SD is the sample
  standard deviation (ddof = 1) of the same runs.
* **ROI** = within 0.35 m (centre distance) of either middle-pair position of the layout
  (the union of two discs). ``T_ROI(k)`` is the time (s) the robot spends in it in run k
  after leaving the nest; ``D_ROI(k) = T_ROI(k) / TRT_k`` (the original c6's fraction).
* **Search anchors** are the ``search_anchor`` events of the manipulation run, in the PI
  frame (nest at the origin, arena axes). A search's anchors move *monotonically towards the
  nest* if their distances to the PI origin never increase up to the first ``reset`` (the
  pseudo-code resets the anchor to the manipulation point once it has reached the nest) and
  there are at least two of them (one step towards the nest); c5 holds for a seed if some
  search of the run does so and the robot's true position comes within 0.4 D of the nest
  (D = nest-feeder distance) after the first search started and before the run ended.
* **Straightness** of a run = D / path length, the path measured over the whole run from its
  first pose (the nest centre): a straight nest-feeder line gives 1 (feeder contact happens
  a little before the centre, so a perfectly straight run gives slightly more than 1).

Modules
-------
``protocol``
    The full and quick protocols and :func:`run_seed`.
``metrics``
    One trace reduced to the per-seed metrics (:func:`trace_metrics`).
``acceptance``
    The criteria c1-c7 over the per-seed metrics (:func:`criteria`).
``plotting``
    Figs. 8 and 9 (:func:`figures`).
"""

from .acceptance import NEAR_NEST_SHARE, STRAIGHTNESS_MIN, at_run, criteria, ratio
from .metrics import (
    ARENA,
    BASELINE_RUNS,
    ROI_RADIUS,
    anchors_monotone,
    baseline_stats,
    leave_index,
    normalised,
    path_length,
    roi_time,
    split_searches,
    straightness,
    trace_metrics,
)
from .plotting import DENSITY_BIN, DENSITY_SIGMA, figure8, figure9, figures, median_seed
from .protocol import FULL, NAME, QUICK, QUICK_TICKS, overrides, run_seed

__all__ = [
    "ARENA",
    "BASELINE_RUNS",
    "DENSITY_BIN",
    "DENSITY_SIGMA",
    "FULL",
    "NAME",
    "NEAR_NEST_SHARE",
    "QUICK",
    "QUICK_TICKS",
    "ROI_RADIUS",
    "STRAIGHTNESS_MIN",
    "anchors_monotone",
    "baseline_stats",
    "criteria",
    "figure8",
    "figure9",
    "figures",
    "leave_index",
    "median_seed",
    "normalised",
    "overrides",
    "path_length",
    "ratio",
    "roi_time",
    "run_seed",
    "at_run",
    "split_searches",
    "straightness",
    "trace_metrics",
]
