r"""``synthant.contextual``: the DAC contextual layer and the Lévy search as a neurosim module.

A thin wrapper around the two engine-free cores, :class:`synthant.memory.ContextualMemory`
(STM, LTM, reliability, recall, memory answer; docs/model.md §1.5, §2) and
:class:`synthant.levy.LevySearch` (docs/model.md §3). Each tick (``step``) the module decodes the
position (``hda_global``), turns each encounter the adaptive layer
delivers into one memory event, runs the missing-landmark check, starts and steps the search,
stores the run at feeder contact, and writes the target vectors that the arbitration circuit
(``contextual.yaml``, not this module) chooses from.

Pieces: :mod:`.params` (:class:`ContextualParams`), :mod:`.encounter` (an encounter's range,
bearing and perceived position), :mod:`.module` (:class:`Contextual`), :mod:`.route_noise`
(``synthant.route_noise``, the OU heading noise the steering applies).

The arena's geometry is read, not configured: landmark radius and pixel width (the range
code), r_det and its hysteresis (the missing check), and the diagonal D (eq. 12's
normalisation, the answer grid, a2) come from the system's ``synthant.arena`` module
(:meth:`synthant.arena.Arena.geometry`, through ``ctx.peers``).

Ports
-----
All sizes come from the parameters; defaults in brackets. Every port is a flat float64 array.
Vector codes are the ``home_vec`` code of ``pi.yaml``: a vector T of length D at angle φ_T
(PI frame, counter-clockwise from +x) is ``h_j = D cos(φ_T − φ_j)``, φ_j = 2πj/N, and
decodes with ``(2/N) Σ_j h_j (cos φ_j, sin φ_j)``; zero when off.

=======================  ===============  ==================================================
port                     size             encoding
=======================  ===============  ==================================================
``encounter_id`` (in)    channels [24]    1 on the hue channel (identity) of each current
                                          encounter (adaptive.yaml); a rising edge (> 0.5
                                          after ≤ 0.5) is one encounter event.
``encounter_size`` (in)  channels         pixels of the encountered landmark at onset, on
                                          its channel: ρ = R / sin(size · pixel width / 2).
``encounter_bearing``    sectors x        the onset sector profile of each encountered
(in)                     channels         landmark (flat index ``k * sectors + s``): β = the
                         [36 x 24]        circular centroid of row k, sector s centred at
                                          egocentric −180° + (s + ½)·360°/S.
``hda_local`` (in)       hda_cells [8]    local HDA accumulators (B, stored as is).
``hda_global`` (in)      hda_cells        global HDA accumulators: position by the normative
                                          decoding (2/N) Σ a_j u_j.
``contact`` (in)         2                ``[nest, feeder]``; the rising edge of feeder
                                          stores the run (STM → LTM).
``odour_on`` (in)        1                chemo_on gate: > 0.5 starts no missing-check
                                          approach (F2) and pre-empts the search.
``behaviour`` (in)       6                the arbitration's winning gate, one-hot: [avoid,
                                          feeder approach, search, memory, vector, explore]
                                          (contextual.yaml); recorded as ``mode``.
``onset_compass``,       hda_cells        compass ``(1 + cos(θ − φ_j)) / 2`` and global HDA
``onset_hda_global``                      of the tick the onset image of this tick's
(in)                                      encounter edges was taken (delayed copies,
                                          contextual.yaml): heading θ by the population
                                          vector, position by (2/N) Σ a_j u_j.
``memory_target``        hda_cells        vector code of the memory-guided target T,
                                          relative to the position (MEMORY_GUIDED, §1.5).
``memory_on``            1                1 while a memory answer exists in this run.
``vector_target``        hda_cells        vector code of G_goal − position, G_goal the
                                          stored nest→feeder vector of the latest sequence.
``vector_on``            1                1 when the LTM holds a sequence.
``search_target``        hda_cells        vector code of the Lévy search's target vector.
``search_on``            1                1 while the search is active.
``confidence``           1                the search's con while it is active, else the
                                          mean r of the identities seen so far (1 if none).
``answer``               angles x         memory answer density of eqs. 1-10 (sum 1) at the
                         distances        last recall, row-major ``[angle, distance]``
                         [36 x 20]        (index ``a * distances + k``): γ_a = 360°·a/angles,
                                          ψ_k = k·distance_max·D/(distances − 1); 0 without.
=======================  ===============  ==================================================

Recorded: ``mode`` (1,) every recorded tick: what the circuit drove, the winning gate of
``behaviour`` as 5 avoid, 4 feeder approach, 3 search, 2 memory, 1 vector, 0 explore (trace
attr ``mode_labels``, the behaviour of each code); ``position`` (2,), the decoded PI
position. Per episode, at its end, one column per landmark of ``landmarks`` (else per
identity channel), NaN for never-seen
identities: ``reliability`` r; ``t_ret``, the last run the landmark was met; ``goal_vectors``
(2 per column), L → feeder = G_goal − P_L on the most recent sequence with L (the §4.1
readout). Trace attributes: ``landmark_ids`` (the column names), ``landmark_channels``,
``channel_hue_deg``, ``answer_angles_deg``, ``answer_distances``, ``mode_labels``.

Events (payload keys in brackets):

* ``encounter`` (id, label, d, r_before, r_after, x, y = p_obs, range = ρ, bearing = β,
  stored, new);
* ``violation`` (id, label, cause = ``displaced`` | ``low_confidence``, d, r_before, r_after);
* ``missing`` (id, label, r_before, r_after, x, y = p_exp);
* ``search``: phase ``start`` (cause = the search kind, theta, con, landmark, x, y = m) and
  phase ``end`` (ended, con, duration in s);
* ``search_anchor`` (t since the search's start, x, y, cause);
* ``sequence`` (uid, segments, x, y = G_goal), at feeder contact.

Decisions (docs/model.md §10 asks for them to be explicit)
-------------------------------------------------
* **The encounter as the circuit gives it.** adaptive.yaml holds one encounter per pass on
  one hue channel (hysteresis, and a winner-take-all that blocks the two channels either
  side) and latches the size and sector profile of the onset image, raising ``encounter_id``
  on the tick the latches hold them. So a rising edge of channel k is taken at once: ρ and β
  from channel k's latches, p_obs = position + ρ (cos, sin)(θ + β) with the position and
  heading of the onset image (``onset_*``, 5 ticks old). B (``hda_local``) and G (position)
  are this tick's; pi.yaml empties hda_local on the next tick.
* **Features** are the identity's one-hot vector (``features = "one_hot"``; a neighbour's
  match is 1 − 2/channels = 0.917 < θ_sel) or the ``encounter_id`` vector clipped to [0, 1].
* **Memory target.** A recall (after every encounter with a non-empty recall) fixes the
  answer's mode V* = ψ*(cos γ*, sin γ*). The path starts at the recalled landmark (F1), so
  by default (``target_origin = "landmark"``) T = V* − (position − p_obs): the displacement
  is counted from the perceived landmark; ``"robot"`` counts it from the robot's position at
  the recall (§1.5 literally, off by ≈ r_det). An empty recall keeps the previous target.
* **Search triggers.** A low-confidence encounter (r before < r_low) starts a
  ``low_confidence`` search (F5: at most one per run, enforced by the search). A displaced
  landmark (d > d_thr) of higher r starts a search of kind ``violation_search`` (default
  ``missing``, the high intensity: the landmark is not where it was expected; ``off`` is the
  literal §1.5, where only missing and low-confidence landmarks search). A missing landmark
  (F2-F4) starts a ``missing`` search. con is seeded with the violating landmark's r after
  eq. 12 (§3.1), so a search seeded above ε ends on its first tick ("confident"): with λ = 2
  one 0.5 m displacement leaves r = 0.79 > ε = 0.6. No nested searches; encounters and
  missing landmarks during a search feed con (post-update r).
* The search is stepped with the odour gate and stopped at the episode's end (event
  ``ended = "episode_end"``). Run index = episode + 1.
* Route noise (§1.6) is not here: ``synthant.route_noise`` publishes it and the steering
  circuit turns the memory and vector targets by it.
"""

from __future__ import annotations

from .encounter import Encounter, encounter_at, landmark_range
from .module import BEHAVIOURS, MODE_CODES, Contextual
from .params import ContextualParams
from .route_noise import RouteNoise, RouteNoiseParams

__all__ = [
    "BEHAVIOURS",
    "MODE_CODES",
    "Contextual",
    "ContextualParams",
    "Encounter",
    "RouteNoise",
    "RouteNoiseParams",
    "encounter_at",
    "landmark_range",
]
