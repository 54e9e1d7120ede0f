"""The Lévy search's inputs and outputs: its parameters, commands and anchors (docs/model.md §3)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from pydantic import Field, NonNegativeFloat, PositiveFloat, model_validator

from neurosim.plugin import Params

#: the two violations that start a search
Kind = Literal["missing", "low_confidence"]

#: reasons a search ends, as reported in :attr:`SearchCommand.ended`
END_CONFIDENT, END_ODOUR, END_TIMEOUT, END_WINDOW_CAP = (
    "confident", "odour", "timeout", "window_cap")


class LevyParams(Params):
    """Parameters of the modified Lévy search (docs/model.md §3, §10; defaults from the spec).

    Attributes
    ----------
    mu, l_min, l_max : float
        Flight-length law (eq. 11, §3.2): μ = 2, [0.05, 1.5] m.
    R_t, tether_half_angle_deg : float
        Tether (§3.2): beyond R_t = 0.6 m from the anchor, the next direction is drawn within
        ±45° of the bearing to the anchor.
    levy_mode : {"walk", "loop"}
        ``walk``: straight flights of length l from wherever the robot is; ``loop``: each
        excursion goes out l/2 from the anchor and returns to it (Reynolds 2008).
    eps : float
        The search ends when con > ε = 0.6.
    theta_miss, theta_lc, theta_floor : float
        θ (s) = θ_miss = 20 for a missing landmark; max(θ_floor, θ_lc·(1 − r/r_low)) with
        θ_lc = 8, floor 1 s, for a low-confidence one.
    r_low : float
        The low-confidence threshold of §1.5, 0.5 (scales θ of a low-confidence search).
    Delta, r_nest : float
        Anchor step towards the nest per window (m), 0.3; an anchor within r_nest = 0.10 m of
        the nest resets to the manipulation point.
    T_search_max : float
        Abort after 120 s (the caller falls back to VECTOR_GUIDED + chemosearch).
    arrive_tol : float
        A window starts only within 0.1 m of the anchor; farther away the robot transits first.
    transit_timeout_min, transit_timeout_factor : float
        A transit times out after max(5 s, 2 · distance / v0) (see the module notes).
    flight_tol, flight_timeout_factor, flight_timeout_extra : float
        Flight end point tolerance (m) and the blocked-flight timeout 2·l/v0 + 2 s.
    v0 : float
        Cruise speed (m/s), which scales the transit and flight timeouts.
    max_lc_per_run : int
        F5: at most one low-confidence search per run (0 disables them, a large value lifts F5).
    max_timeouts_per_run : int or None
        Once this many searches of a run have ended at ``T_search_max`` (confidence could not
        be regained), the run starts no more: the ant follows the stored feeder vector and the
        odour (§3.1's abort) instead of searching again at the next missing landmark.
        ``None``: no limit.
    lc_max_windows : int, optional
        F5's extra option: end a low-confidence search after this many windows (``None``: off).
    con_mode : {"events", "distinct"}
        con over all encounter events (§3.1) or over distinct identities, each with its latest
        r (F5's option; needs ``ids`` in :meth:`LevySearch.step`).
    theta_fixed : float, optional
        Experiment (b) (§4.2): every search uses this θ (s) whatever its kind and the
        violating landmark's r; ``None`` (default) uses θ_miss / θ_lc as above. An explicit
        ``theta`` passed to :meth:`LevySearch.start` still wins.
    theta_reading : {"dwell", "reach", "range"}
        How θ acts (module notes): dwell time per anchor (§3.1), anchor step per window, or the
        walk's extent (tether radius and longest flight) around the anchor.
    reach_window, reach_theta_ref : float
        Under ``reach`` and ``range``: window length (s) and the θ at which the anchor step
        (``reach``) or the extent (``range``) is the default one.
    """

    mu: float = Field(2.0, ge=1.0, le=3.0)
    l_min: PositiveFloat = 0.05
    l_max: PositiveFloat = 1.5
    R_t: PositiveFloat = 0.6
    tether_half_angle_deg: float = Field(45.0, ge=0.0, le=180.0)
    levy_mode: Literal["walk", "loop"] = "walk"
    eps: float = Field(0.6, ge=0.0, le=1.0)
    theta_miss: PositiveFloat = 20.0
    theta_lc: PositiveFloat = 8.0
    theta_floor: PositiveFloat = 1.0
    r_low: PositiveFloat = 0.5
    Delta: PositiveFloat = 0.3
    r_nest: NonNegativeFloat = 0.10
    T_search_max: PositiveFloat = 120.0
    arrive_tol: PositiveFloat = 0.1
    transit_timeout_min: PositiveFloat = 5.0
    transit_timeout_factor: PositiveFloat = 2.0
    flight_tol: PositiveFloat = 0.01
    flight_timeout_factor: PositiveFloat = 2.0
    flight_timeout_extra: NonNegativeFloat = 2.0
    v0: PositiveFloat = 0.15
    max_lc_per_run: int = Field(1, ge=0)
    max_timeouts_per_run: int | None = Field(1, ge=1)
    lc_max_windows: int | None = Field(None, ge=1)
    con_mode: Literal["events", "distinct"] = "events"
    theta_fixed: PositiveFloat | None = None
    theta_reading: Literal["dwell", "reach", "range"] = "dwell"
    reach_window: PositiveFloat = 8.0
    reach_theta_ref: PositiveFloat = 8.0

    @model_validator(mode="after")
    def _check(self) -> LevyParams:
        if self.l_min >= self.l_max:
            raise ValueError(f"l_min ({self.l_min}) must be below l_max ({self.l_max})")
        return self


@dataclass
class SearchCommand:
    """What the search wants this tick.

    Attributes
    ----------
    phase : {"idle", "transit", "walk", "done"}
        ``done`` on the tick the search ends (then ``ended`` says why), ``idle`` when inactive.
    target : numpy.ndarray
        Target vector T (PI frame, relative to the position, m) for the steering circuit;
        zero when idle or done.
    con : float
        Running mean confidence (NaN when idle).
    anchor : numpy.ndarray or None
        The current anchor i (PI frame).
    ended : str or None
        ``"confident"``, ``"odour"``, ``"timeout"`` or ``"window_cap"`` on the ending tick.
    """

    phase: str
    target: np.ndarray = field(default_factory=lambda: np.zeros(2))
    con: float = math.nan
    anchor: np.ndarray | None = None
    ended: str | None = None


@dataclass(frozen=True)
class AnchorEvent:
    """One anchor of a search: time since the search started (s), position, and why it is there.

    ``cause`` is ``"start"`` (the manipulation point), ``"propagate"`` (Δ towards the nest),
    ``"reset"`` (back to the manipulation point from the nest) or ``"unreachable"`` (propagated
    after a transit timeout).
    """

    t: float
    x: float
    y: float
    cause: str
