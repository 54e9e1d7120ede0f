r"""The modified Lévy-walk search of the contextual layer (model.md §3): a pure, engine-free core.

Nothing here knows about neurosim's engine: the contextual module (``synthant.contextual``)
calls :meth:`LevySearch.step` once per tick with plain numbers and writes the target vector of
the returned :class:`SearchCommand` to its ``search_target`` port, which the steering circuit
turns into motor commands.

Pieces
------
:mod:`.flights`
    Truncated inverse-power flight lengths (eq. 11, the §3.2 inverse transform), the analytic
    law and the maximum-likelihood exponent, for the sanity tests of §4.
:mod:`.params`
    :class:`LevyParams`, and the :class:`SearchCommand` and :class:`AnchorEvent` it reports.
:mod:`.search`
    :class:`LevySearch`, the state machine of §3.1: dwell windows of length θ of a Lévy walk
    anchored at ``i``, the anchor propagating towards the nest (the PI origin) by Δ per window
    and resetting to the manipulation point ``m`` once it reaches the nest, until the running
    mean confidence ``con`` exceeds ε; odour pre-empts it and ``T_search_max`` aborts it.

Decisions the spec leaves open (§10 asks for them to be explicit)
----------------------------------------------------------------
* **F5 is enforced here:** :meth:`LevySearch.start` refuses a second low-confidence search in the
  same run (call :meth:`LevySearch.new_run` at each episode start); missing-landmark searches are
  not limited here (F3, once per identity per run, is the expectation check's job).
* A violation during a search does not start a nested search (§3.1): ``start`` returns False
  while a search is active; the caller passes the encounter to ``step`` as usual.
* **Unreachable anchor:** a transit lasts at most ``max(transit_timeout_min,
  transit_timeout_factor · distance / v0)``; on timeout the anchor is abandoned without a dwell
  window and propagates as if its window had ended (cause ``"unreachable"`` in
  :attr:`LevySearch.anchors`). An anchor inside an obstacle would otherwise hold the tethered
  walk against it forever.
* Encounters during a transit do not change ``con`` (§3.1: "no con updates in transit").
* A flight ends when the robot is ``l`` from the flight's start, within ``flight_tol`` of its
  end point, after ``flight_timeout_factor · l / v0 + flight_timeout_extra`` seconds (a blocked
  flight), or when the caller reports AVOID (``avoiding=True``: §3.2 truncates the flight).
* ``T_search_max`` counts from :meth:`start` and is checked every tick (transit included).
* **θ readings** (§10.3 asks for a second one): ``theta_reading="dwell"`` is §3.1 (θ is the
  dwell time per anchor, Δ per window). ``"reach"`` is our proposal for Fig. 7: every window
  lasts ``reach_window`` and θ sets how far the anchor steps back per window,
  Δ_eff = Δ · θ / ``reach_theta_ref``; a more intense search returns to familiar terrain sooner,
  which is the only mechanism by which con rises (§10.3), so T_ε should fall with θ.
  ``"range"`` reads θ as the search's spatial intensity: windows last ``reach_window``, the
  anchor steps Δ, and the tether radius and the longest flight scale with θ / ``reach_theta_ref``
  (R_t = 0.3, 0.6, 1.2 m for θ = 4, 8, 16 s), so a more intense search covers a wider disc
  around each anchor and meets the familiar landmarks beside it sooner.
"""

from .flights import levy_cdf, levy_fisher_information, levy_lengths, levy_median, levy_mle_mu
from .params import (
    END_CONFIDENT,
    END_ODOUR,
    END_TIMEOUT,
    END_WINDOW_CAP,
    AnchorEvent,
    Kind,
    LevyParams,
    SearchCommand,
)
from .search import LevySearch

__all__ = [
    "END_CONFIDENT",
    "END_ODOUR",
    "END_TIMEOUT",
    "END_WINDOW_CAP",
    "AnchorEvent",
    "Kind",
    "LevyParams",
    "LevySearch",
    "SearchCommand",
    "levy_cdf",
    "levy_fisher_information",
    "levy_lengths",
    "levy_median",
    "levy_mle_mu",
]
