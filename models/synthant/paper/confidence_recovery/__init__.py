r"""Experiment (b): confidence recovery versus search intensity θ (model.md §4.2, Fig. 7; §10.3).

Protocol per seed (``systems/experiments/confidence_recovery.yaml``, arena C of experiment (c)):

1. runs 1-21 unmanipulated → state S21;
2. run 22 (M1, M2 removed; default θ) → state S22;
3. for each reading of θ (``dwell``: §3.1, θ the dwell time per anchor; ``reach``: our
   proposal, θ sets the anchor's step back towards the nest per fixed 8 s window, see
   :mod:`synthant.levy`) and each θ ∈ {4, 8, 16} s (``theta_fixed``: every search of the run
   uses it):

   * **low-confidence case**: run 23 from S22; the first encounter of a restored landmark
     (r ≈ 0.14 → 0.34 after the confirmation) starts a low-confidence search;
   * **missing case**: run 22 from S21; the missing middle pair starts a missing search.

Per condition: con(t) of the first search of the run that belongs to the middle pair
(``landmark`` of the ``search`` start event on a hue channel of M1 or M2), from its onset for
120 s, and T_ε, the time from its start to its end with con > ε ("confident"); ``inf`` when
it ends otherwise (odour, timeout, episode end).

Decisions
---------
* **con(t)** at search time k·dt is the module's con output of the tick t0 + k (the
  ``confidence`` group one tick later, module outputs reach their groups next tick) while the
  search runs; from its end on, the value it ended with (the ``search`` end event's ``con``:
  the ending tick already writes the mean r to the port). A search is over when it ends, so
  its con holds; the curves are resampled at the tick nearest each whole second.
* **No search** (the run never started one for the middle pair, e.g. it reached the feeder
  first, or another search was running): the condition has no curve and T_ε = NaN; such runs
  are excluded from b1's share and counted (``n_no_search``).

Modules
-------
``protocol``
    Protocols, θ conditions and :func:`run_seed` (the legs of one seed).
``metrics``
    con(t) and T_ε of a branch trace (:func:`search_from_trace`).
``acceptance``
    The criteria b1 and b2 over the per-seed results (:func:`criteria`).
``plotting``
    Fig. 7 (:func:`figures`).

``python -m synthant.paper.confidence_recovery SEED ... -o DIR [--quick]`` runs seeds and
writes their criteria and Fig. 7.
"""

from .acceptance import criteria, curves, mann_whitney_less, t_eps_values
from .metrics import EPS, extract_search, middle_channels, search_from_trace
from .plotting import figures
from .protocol import (
    CASES,
    FULL,
    MIDDLE,
    NAME,
    QUICK,
    READINGS,
    SEARCH_KEY,
    THETAS,
    Protocol,
    condition_key,
    condition_overrides,
    protocol_overrides,
    run_leg,
    run_seed,
)

__all__ = [
    "CASES",
    "EPS",
    "FULL",
    "MIDDLE",
    "NAME",
    "Protocol",
    "QUICK",
    "READINGS",
    "SEARCH_KEY",
    "THETAS",
    "condition_key",
    "condition_overrides",
    "criteria",
    "curves",
    "extract_search",
    "figures",
    "mann_whitney_less",
    "middle_channels",
    "protocol_overrides",
    "run_leg",
    "run_seed",
    "search_from_trace",
    "t_eps_values",
]
