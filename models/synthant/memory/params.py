"""Parameters of the contextual layer (docs/model.md §8 names, §10 defaults)."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import ConfigDict, Field, NonNegativeFloat, PositiveFloat, PositiveInt

from neurosim.plugin import Params


class MemoryParams(Params):
    """Parameters of the contextual layer (keys of model.md §8; defaults with §10 applied).

    Attributes
    ----------
    N_S, N_L : int
        STM capacity in segments (ring buffer) and LTM capacity in sequences (FIFO).
    theta_sel : float
        Absolute selection threshold on the *un-boosted* match (F6: 0.93, applied before τ).
    rho_WTA : float
        Relative selection: keep collectors c ≥ rho_WTA·max(c).
    tau_reset, alpha_tau : float
        Chaining trigger of the next segment, relaxing as τ ← 1 + (τ − 1)(1 − α_τ) per tick.
    a1, k1, a2, k2 : float
        Variances f1(r) = a1·e^{k1·r} (rad²) and f2(r) = a2·e^{k2·r} (m²); k < 0 so the variance
        shrinks as r grows (§2.3). ``a2 = None`` means (0.5·D)².
    lambda_ : float
        Decay rate of eq. 12 (key ``lambda``).
    d_thr, eta : float
        Discrepancy threshold of eq. 12 and the Rule A growth step (F7: 0.2).
    reliability_rule : {"exp_linear", "frequency"}
        Rule A (eq. 12, default) or Rule B (running mean of binary outcomes, Table I).
    confirm : {"per_run", "per_encounter"}
        Rule A's growth: by η at the first confirming encounter of an identity in a run only
        (default: later sightings in that run repeat the same evidence), or at every one.
    r_low : float
        An encounter with r (before the update) below this is a low-confidence violation.
    path_weight : {"eq10", "mean_r"}
        Component weights t_i/t_tot (eq. 10), or times the mean r of the path's segments (Fig. 3C).
    t_ret_mode : {"segment_last_seen", "sequence_acq"}
        Retention time of a component: last run L was seen, or the sequence's acquisition run.
    diagonal : float
        Arena diagonal D in m: d = ‖p_obs − p_exp‖/D, and the scale of a2 and of the grid.
    r_det, hysteresis, missing_radius : float
        F2: L is missing when the robot came within ``missing_radius·r_det`` of p_exp(L) and left
        beyond ``r_det + hysteresis`` without perceiving L.
    missing_in_odour : {"resolve", "pause"}
        F2 starts no approach in FEEDER_APPROACH. ``resolve``: one begun before the odour is
        still judged when the robot leaves; ``pause``: it waits until the odour is gone (the
        earlier behaviour: the run ends at the feeder first, so an expected place near the
        odour zone was never checked).
    angle_step_deg, distance_step, distance_max : float
        Answer grid: γ every ``angle_step_deg`` in [0, 360), ψ every ``distance_step·D`` in
        [0, ``distance_max·D``].
    """

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    N_S: PositiveInt = Field(20, description="STM capacity (segments)")
    N_L: PositiveInt = Field(50, description="LTM capacity (sequences)")
    theta_sel: float = Field(0.93, description="selection threshold on the un-boosted match (F6)")
    rho_WTA: float = Field(0.95, ge=0.0, le=1.0, description="relative (%-WTA) selection")
    tau_reset: PositiveFloat = Field(1.2, description="trigger of the next segment after use")
    alpha_tau: float = Field(0.0023, ge=0.0, le=1.0, description="trigger relaxation per tick")
    a1: PositiveFloat = Field(math.radians(60.0) ** 2, description="f1(0), rad²")
    k1: float = Field(2.0 * math.log(10.0 / 60.0), description="f1 exponent (< 0)")
    a2: PositiveFloat | None = Field(None, description="f2(0), m²; None = (0.5·D)²")
    k2: float = Field(2.0 * math.log(0.05 / 0.5), description="f2 exponent (< 0)")
    lambda_: NonNegativeFloat = Field(2.0, alias="lambda", description="eq. 12 decay rate")
    d_thr: float = Field(0.06, ge=0.0, le=1.0, description="eq. 12 discrepancy threshold")
    eta: float = Field(0.2, ge=0.0, le=1.0, description="Rule A linear growth step (F7)")
    reliability_rule: Literal["exp_linear", "frequency"] = "exp_linear"
    confirm: Literal["per_run", "per_encounter"] = "per_run"
    r_low: float = Field(0.5, ge=0.0, le=1.0, description="low-confidence threshold")
    path_weight: Literal["eq10", "mean_r"] = "eq10"
    t_ret_mode: Literal["segment_last_seen", "sequence_acq"] = "segment_last_seen"
    diagonal: PositiveFloat = Field(3.0 * math.sqrt(2.0), description="arena diagonal D, m")
    r_det: PositiveFloat = Field(0.30, description="encounter radius, m")
    hysteresis: NonNegativeFloat = Field(0.05, description="re-encounter hysteresis, m")
    missing_radius: PositiveFloat = Field(0.8, description="F2 approach radius / r_det")
    missing_in_odour: Literal["resolve", "pause"] = "resolve"
    angle_step_deg: PositiveFloat = Field(1.0, description="answer grid angle step, deg")
    distance_step: PositiveFloat = Field(0.01, description="answer grid distance step / D")
    distance_max: PositiveFloat = Field(1.0, description="answer grid distance range / D")

    @property
    def a2_value(self) -> float:
        """Return a2 with the default (0.5·D)² resolved."""
        return self.a2 if self.a2 is not None else (0.5 * self.diagonal) ** 2

