"""Experiment (a): landmark stability learning (model.md §4.1, Table I, Fig. 6; corrections §10).

Protocol (``systems/experiments/landmark_stability.yaml``): training runs without manipulation
until all ten landmarks have been met (at least 10 runs, at most 20, §4.1 step 1), then 10 test
runs with L1..L9 re-placed before each. The training is run in legs: runs 1..10, then one run
at a time while a landmark is still unseen; the test phase is one more leg whose displacement
and route-noise schedule are moved to start after the training actually run.

Readouts A, B and C (after the training, after test run 5, after test run 10) read the
per-episode datasets of the contextual module (r, t_ret and L → feeder per landmark) and the
landmark positions of the arena: V_L = (current nest → L) + (G_goal − P_L), one mixture
component per landmark (eq. 10, weight t_ret,L / Σ t_ret, variances f(r_L)).

Modules
-------
``protocol``
    The training and test legs of one seed (:func:`run_seed`).
``metrics``
    The legs' per-episode rows, the readouts and the per-seed metrics (:func:`metrics`).
``acceptance``
    The criteria a1-a6 over the per-seed metrics (:func:`criteria`).
``plotting``
    Table I and the Fig. 6 panels (:func:`figures`).
"""

from .acceptance import ANGLE_TOL_DEG, DIST_TOL, criteria, readout_value
from .metrics import N_SAMPLES, PEAK_SHARE, count_modes, episode_rows, metrics, readout
from .plotting import figures, table_rows
from .protocol import MAX_TRAIN, N_TEST, N_TRAIN, NAME, QUICK, STABLE, run_seed

__all__ = [
    "ANGLE_TOL_DEG",
    "DIST_TOL",
    "MAX_TRAIN",
    "NAME",
    "N_SAMPLES",
    "N_TEST",
    "N_TRAIN",
    "PEAK_SHARE",
    "QUICK",
    "STABLE",
    "count_modes",
    "criteria",
    "episode_rows",
    "figures",
    "metrics",
    "readout",
    "readout_value",
    "run_seed",
    "table_rows",
]
