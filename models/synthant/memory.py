r"""The DAC contextual layer of the SyntheticAnt as a pure, engine-free core (spec §1.5, §2, §10).

:class:`ContextualMemory` holds the short-term memory (STM, a ring buffer of segments), the
long-term memory (LTM, a FIFO list of sequences), one reliability r and one retention time t_ret
per landmark identity, and the DAC triggers τ used for chaining. A neurosim Module calls it with
plain numpy arrays, once per event (encounter, goal) or per tick (missing check, memory answer):

.. code-block:: python

    mem = ContextualMemory(MemoryParams())
    mem.start_run(run)                                     # at the start of every foraging run
    res = mem.on_encounter(identity, e, p_obs, B, G, tick)  # one encounter event (after hysteresis)
    if res.stored: reset the local HDA B
    rec = mem.recall(e, tick)                               # matching, collectors, chaining
    ans = mem.memory_answer(rec)                            # eqs. 1-10 on the (γ, ψ) grid
    for miss in mem.check_missing(position, tick, perceived): ...   # F2-F4, every tick but odour
    mem.on_goal(B, G, tick)                                 # feeder contact: STM -> LTM; reset B

Frames and vectors: ``p_obs``, ``G`` and every position are 2-vectors in the path-integration
frame (nest at the origin). ``B`` is the local HDA set (N_h accumulator values), stored as is so
that HDA sets can be added (:func:`hda_path`, :func:`decode_hda`).

Decisions taken here (spec §1.5, §2.4, §2.6, §10):

* Segments store the perceived landmark position P as well as G (F1). P is the expectation of
  eq. 12, the target of the missing check, and the start of every path vector V = P_goal − P_j,
  where P_goal = G for the feeder segment.
* Reliability and retention time are tables per identity, shared by all segments (§1.5 default);
  a never-seen identity starts at r = 1.
* t_ret of identity L is the index of the latest run in which L was encountered
  (``t_ret_mode = "segment_last_seen"``), or the sequence's acquisition run (``"sequence_acq"``).
* Eq. 12 fires once per encounter event (a second call with the same identity and tick is the same
  event and is ignored), with the expectation of the most recently written LTM segment of L.
* τ decays lazily from the tick at which it was set, so no per-tick call is needed for it; the
  triggers are reset to 1 at the start of each run (tick counters may restart per episode).
* The path through the nest (Fig. 3C) is used when the goal segment is not on the recalled
  sequence (a landmark-to-landmark query); for the feeder goal it is always on the same sequence.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Literal

import numpy as np
from pydantic import ConfigDict, Field, NonNegativeFloat, PositiveFloat, PositiveInt

from neurosim.types.base import Params

#: identity of the goal (feeder) segment that ends every LTM sequence
GOAL = -1

_LOG_2PI = math.log(2.0 * math.pi)


# --------------------------------------------------------------------------- parameters


class MemoryParams(Params):
    """Parameters of the contextual layer (keys as spec §8 names them; defaults with §10 applied).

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
    r_low: float = Field(0.5, ge=0.0, le=1.0, description="low-confidence threshold")
    path_weight: Literal["eq10", "mean_r"] = "eq10"
    t_ret_mode: Literal["segment_last_seen", "sequence_acq"] = "segment_last_seen"
    diagonal: PositiveFloat = Field(3.0 * math.sqrt(2.0), description="arena diagonal D, m")
    r_det: PositiveFloat = Field(0.30, description="encounter radius, m")
    hysteresis: NonNegativeFloat = Field(0.05, description="re-encounter hysteresis, m")
    missing_radius: PositiveFloat = Field(0.8, description="F2 approach radius / r_det")
    angle_step_deg: PositiveFloat = Field(1.0, description="answer grid angle step, deg")
    distance_step: PositiveFloat = Field(0.01, description="answer grid distance step / D")
    distance_max: PositiveFloat = Field(1.0, description="answer grid distance range / D")

    @property
    def a2_value(self) -> float:
        """Return a2 with the default (0.5·D)² resolved."""
        return self.a2 if self.a2 is not None else (0.5 * self.diagonal) ** 2


# --------------------------------------------------------------------------- HDA sets


@lru_cache(maxsize=8)
def directions(n: int) -> np.ndarray:
    """Return the ``(n, 2)`` unit vectors u_j = (cos 2πj/n, sin 2πj/n) of an n-cell code.

    Cached and read-only: the codes are decoded and written every tick.
    """
    phi = 2.0 * np.pi * np.arange(n) / n
    u = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    u.flags.writeable = False
    return u


def decode_hda(a) -> np.ndarray:
    r"""Decode an HDA set (or a sum of sets) into a 2-vector.

    Notes
    -----
    vec(a) = (2/N_h)·Σ_j a_j·u_j with u_j = (cos 2πj/N_h, sin 2πj/N_h); exact for uniform
    spacing and N_h ≥ 3, and blind to a common offset (Σ_j u_j = 0), so the accumulator's path
    length term cancels.
    """
    a = np.asarray(a, dtype=float)
    n = a.shape[-1]
    return (2.0 / n) * (a @ directions(n))


def hda_path(b_from: Sequence, j: int, b_to: Sequence, g: int, same: bool) -> np.ndarray:
    r"""Combine HDA sets from segment j of one sequence to segment g of another (Fig. 3C).

    Parameters
    ----------
    b_from, b_to : sequence of (N_h,) arrays
        The B sets of the recalled sequence l and of the goal's sequence l'.
    j, g : int
        Indices of the recalled and the goal segment.
    same : bool
        Whether l' = l (then ``b_to`` is ignored).

    Returns
    -------
    (2,) ndarray
        Σ_{m=j+1..g} B_{l,m} when l' = l, else the path through the nest
        −Σ_{m≤j} B_{l,m} + Σ_{m≤g} B_{l',m}, decoded once.
    """
    if same:
        total = np.sum(np.asarray(b_from[j + 1:g + 1], dtype=float), axis=0)
        if j >= g:  # backwards along the sequence
            total = -np.sum(np.asarray(b_from[g + 1:j + 1], dtype=float), axis=0)
    else:
        total = (np.sum(np.asarray(b_to[:g + 1], dtype=float), axis=0)
                 - np.sum(np.asarray(b_from[:j + 1], dtype=float), axis=0))
    return decode_hda(total) if np.ndim(total) else np.zeros(2)


# --------------------------------------------------------------------------- data


@dataclass
class Segment:
    """One segment: features, identity, HDA set, positions and DAC trigger (spec §1.5, F1).

    r and t_ret are per identity and live in the memory's tables (§1.5 default).
    """

    identity: int
    e: np.ndarray | None  # feature prototype; None for the goal segment
    B: np.ndarray  # local HDA set: displacement from the previous event
    G: np.ndarray  # robot position (global HDA decoded) at storage
    P: np.ndarray  # perceived landmark position (F1); = G for the goal segment
    run: int  # run in which the segment was stored
    tick: int
    tau: float = 1.0  # trigger value at tau_tick
    tau_tick: int = 0

    @property
    def is_goal(self) -> bool:
        """Whether this is the feeder segment."""
        return self.identity == GOAL

    def to_dict(self) -> dict[str, Any]:
        """Return plain data (copies)."""
        return {"identity": self.identity, "e": None if self.e is None else self.e.copy(),
                "B": self.B.copy(), "G": self.G.copy(), "P": self.P.copy(), "run": self.run,
                "tick": self.tick, "tau": self.tau, "tau_tick": self.tau_tick}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Segment:
        """Inverse of :meth:`to_dict`."""
        arr = {k: None if d[k] is None else np.array(d[k], dtype=float) for k in ("e", "B", "G",
                                                                                  "P")}
        return cls(identity=int(d["identity"]), run=int(d["run"]), tick=int(d["tick"]),
                   tau=float(d["tau"]), tau_tick=int(d["tau_tick"]), **arr)


@dataclass
class LTMSequence:
    """One LTM sequence: the STM copied at feeder contact, ending with the goal segment."""

    uid: int  # unique over the memory's life (indices shift when FIFO forgets)
    acq_run: int
    segments: list[Segment]

    def to_dict(self) -> dict[str, Any]:
        """Return plain data."""
        return {"uid": self.uid, "acq_run": self.acq_run,
                "segments": [s.to_dict() for s in self.segments]}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> LTMSequence:
        """Inverse of :meth:`to_dict`."""
        return cls(uid=int(d["uid"]), acq_run=int(d["acq_run"]),
                   segments=[Segment.from_dict(s) for s in d["segments"]])


@dataclass(frozen=True)
class EncounterResult:
    """Outcome of one encounter event (or of a missing landmark, ``missing=True``).

    Attributes
    ----------
    identity : int
    d : float or None
        Normalized discrepancy of eq. 12 (1 for a missing landmark); None without an expectation.
    r_before, r_after : float
        Reliability of the identity before and after the update.
    expected : (2,) ndarray or None
        p_exp: P of the most recently written LTM segment of the identity.
    new_identity : bool
        First ever encounter (r starts at 1).
    stored : bool
        A segment was appended to the STM (reset the local HDA B); False for a consecutive
        duplicate, which only refreshes t_ret.
    violation : bool
        d > d_thr (a missing landmark always).
    low_confidence : bool
        r_before < r_low on an encounter of a known identity: a low-intensity violation (§1.5).
    missing : bool
        The high-intensity violation of a missing expected landmark (F2-F4).
    duplicate_event : bool
        The same event was reported again (same identity and tick): nothing was updated.
    """

    identity: int
    d: float | None
    r_before: float
    r_after: float
    expected: np.ndarray | None
    new_identity: bool = False
    stored: bool = False
    violation: bool = False
    low_confidence: bool = False
    missing: bool = False
    duplicate_event: bool = False


@dataclass(frozen=True)
class Recalled:
    """One recalled segment (l, j): sequence uid, segment index, match and collector."""

    uid: int
    index: int
    identity: int
    match: float  # 1 − ‖e − e_lj‖₁ / dim(e), un-boosted
    collector: float  # match · τ_lj


@dataclass(frozen=True)
class Component:
    """One mixture component: a path V_i = [γ_i, ψ_i] with its weight and variances."""

    gamma: float
    psi: float
    weight: float  # normalized, Σ = 1
    var_gamma: float
    var_psi: float
    r: float
    t_ret: float
    uid: int = -1
    index: int = -1
    goal_uid: int = -1
    goal_index: int = -1
    through_nest: bool = False
    vector: np.ndarray = field(default_factory=lambda: np.zeros(2))

    @property
    def peak(self) -> float:
        """Peak height w/(2π σ_γ σ_ψ) (the readout's h_L, §4.1)."""
        return self.weight / (2.0 * math.pi * math.sqrt(self.var_gamma * self.var_psi))


@dataclass(frozen=True)
class AnswerGrid:
    """The (angle, distance) grid of the memory answer; density[i, k] is at (gamma[i], psi[k])."""

    gamma: np.ndarray
    psi: np.ndarray

    @classmethod
    def from_params(cls, p: MemoryParams) -> AnswerGrid:
        """Grid of spec §2.4: γ every 1° in [0, 2π), ψ every 0.01·D in [0, D]."""
        n_a = max(1, round(360.0 / p.angle_step_deg))
        step = p.distance_step * p.diagonal
        n_d = int(math.floor(p.distance_max / p.distance_step + 1e-9)) + 1
        return cls(2.0 * np.pi * np.arange(n_a) / n_a, step * np.arange(n_d))


@dataclass(frozen=True)
class MemoryAnswer:
    """The memory answer of eqs. 1-10 and what MEMORY_GUIDED needs from it.

    Attributes
    ----------
    density : (n_angle, n_distance) ndarray
        The mixture on the grid, normalized to sum 1 (None if there are no components).
    mode : (float, float)
        Grid mode (γ*, ψ*).
    mean : (float, float)
        Circular mean of γ and mean of ψ under the grid density.
    components : tuple of Component
    dominant : int
        Index of the component with the highest peak (weight × density).
    next_identity : int or None
        Next landmark on the dominant path (None if the next segment is the goal, or for a
        path through the nest, which is a shortcut that visits no stored landmark).
    next_position : (2,) ndarray or None
        Its expected position P.
    """

    grid: AnswerGrid
    density: np.ndarray | None
    mode: tuple[float, float] | None
    mean: tuple[float, float] | None
    components: tuple[Component, ...]
    dominant: int | None
    next_identity: int | None
    next_position: np.ndarray | None


# --------------------------------------------------------------------------- mixture (eqs. 1-10)


def variances(r: float, p: MemoryParams) -> tuple[float, float]:
    r"""Return (f1(r), f2(r)) = (a1·e^{k1·r}, a2·e^{k2·r}), the variances of eqs. 7-8."""
    return p.a1 * math.exp(p.k1 * r), p.a2_value * math.exp(p.k2 * r)


def mixture_density(components: Sequence[Component], grid: AnswerGrid) -> np.ndarray:
    r"""Evaluate eq. 10 on the grid, normalized to sum 1.

    Notes
    -----
    P(γ, ψ) ∝ Σ_i w_i · N(wrap(γ − γ_i); 0, f1(r_i)) · N⁺(ψ; ψ_i, f2(r_i)), with N⁺ the normal
    truncated to ψ ≥ 0 and renormalized (divided by Φ(ψ_i/σ_ψ)), and the constant of eqs. 4/9
    dropped. Computed in log space (log-sum-exp) so that no memory contents underflow to an
    all-zero grid.
    """
    if not components:
        raise ValueError("mixture of no components")
    from scipy.special import log_ndtr, logsumexp

    logs = []
    for c in components:
        dg = (grid.gamma - c.gamma + np.pi) % (2.0 * np.pi) - np.pi
        lg = -0.5 * dg * dg / c.var_gamma - 0.5 * (_LOG_2PI + math.log(c.var_gamma))
        sd = math.sqrt(c.var_psi)
        lp = (-0.5 * ((grid.psi - c.psi) / sd) ** 2 - 0.5 * (_LOG_2PI + math.log(c.var_psi))
              - float(log_ndtr(c.psi / sd)))
        logs.append(math.log(c.weight) + lg[:, None] + lp[None, :])
    lm = logsumexp(np.stack(logs), axis=0)
    lm -= lm.max()
    dens = np.exp(lm)
    return dens / dens.sum()


def components_from(vectors: Sequence, rs: Sequence[float], t_rets: Sequence[float],
                    p: MemoryParams, extra_weights: Sequence[float] | None = None,
                    **meta_lists) -> list[Component]:
    """Build components from path vectors (2-vectors), reliabilities and retention times.

    Weights are t_i/t_tot (eq. 10), times ``extra_weights`` if given (``path_weight = mean_r``),
    renormalized; if all are zero the components weigh equally.
    """
    t = np.asarray(t_rets, dtype=float)
    w = np.maximum(t, 0.0)
    if extra_weights is not None:
        w = w * np.maximum(np.asarray(extra_weights, dtype=float), 0.0)
    w = w / w.sum() if w.sum() > 0 else np.full(len(w), 1.0 / max(1, len(w)))
    out = []
    for i, (v, r) in enumerate(zip(vectors, rs, strict=True)):
        v = np.asarray(v, dtype=float)
        vg, vp = variances(float(r), p)
        meta = {k: vals[i] for k, vals in meta_lists.items()}
        out.append(Component(gamma=math.atan2(v[1], v[0]) % (2.0 * math.pi),
                             psi=float(np.hypot(v[0], v[1])), weight=float(w[i]), var_gamma=vg,
                             var_psi=vp, r=float(r), t_ret=float(t[i]), vector=v.copy(), **meta))
    return out


def answer_from(components: Sequence[Component], grid: AnswerGrid) -> MemoryAnswer:
    """Evaluate the mixture and read out mode, mean and the dominant component."""
    if not components:
        return MemoryAnswer(grid, None, None, None, (), None, None, None)
    dens = mixture_density(components, grid)
    i, k = np.unravel_index(int(np.argmax(dens)), dens.shape)
    pa = dens.sum(axis=1)
    mean_g = math.atan2(float(pa @ np.sin(grid.gamma)), float(pa @ np.cos(grid.gamma)))
    mean_p = float(dens.sum(axis=0) @ grid.psi)
    dom = int(np.argmax([c.peak for c in components]))
    return MemoryAnswer(grid, dens, (float(grid.gamma[i]), float(grid.psi[k])),
                        (mean_g % (2.0 * math.pi), mean_p), tuple(components), dom, None, None)


def sample_distance(components: Sequence[Component], n: int,
                    rng: np.random.Generator) -> np.ndarray:
    """Draw n distances ψ from the mixture (truncated normals), for the §4.1 secondary skewness."""
    from scipy.stats import truncnorm

    w = np.array([c.weight for c in components])
    idx = rng.choice(len(components), size=n, p=w / w.sum())
    out = np.empty(n)
    for i, c in enumerate(components):
        m = idx == i
        if m.any():
            sd = math.sqrt(c.var_psi)
            out[m] = truncnorm.rvs(-c.psi / sd, np.inf, loc=c.psi, scale=sd, size=int(m.sum()),
                                   random_state=rng)
    return out


# --------------------------------------------------------------------------- the memory


class ContextualMemory:
    """STM, LTM, per-identity reliability, recall with chaining, memory answer (spec §1.5, §2).

    Parameters
    ----------
    params : MemoryParams, optional
        Spec defaults with the §10 corrections if omitted.
    """

    def __init__(self, params: MemoryParams | None = None) -> None:
        self.p = params if params is not None else MemoryParams()
        self.grid = AnswerGrid.from_params(self.p)
        self.run = 1
        self.stm: deque[Segment] = deque(maxlen=self.p.N_S)
        self.ltm: deque[LTMSequence] = deque()
        self._next_uid = 0
        self.r: dict[int, float] = {}  # reliability per identity
        self.n: dict[int, int] = {}  # encounters counted by Rule B
        self.t_ret: dict[int, int] = {}  # latest run in which the identity was encountered
        self._expect: dict[int, np.ndarray] | None = None  # cache of p_exp per identity
        self._missing_fired: set[int] = set()  # F3: identities reported missing this run
        self._approach: dict[int, bool] = {}  # F2: identity → perceived during current approach
        self._last_event: tuple[int, int] | None = None
        self._last_result: EncounterResult | None = None
        self.last_recall: list[Recalled] = []
        self.forgotten = 0  # sequences dropped by FIFO

    # ---------------------------------------------------------------- bookkeeping

    def start_run(self, run: int) -> None:
        """Begin foraging run ``run`` (global index, first run 1): clear STM, F3 flags, triggers."""
        self.run = int(run)
        self.stm.clear()
        self._missing_fired.clear()
        self._approach.clear()
        self._last_event = None
        self._last_result = None
        self.last_recall = []
        for seq in self.ltm:
            for s in seq.segments:
                s.tau, s.tau_tick = 1.0, 0

    def reliability(self, identity: int) -> float:
        """Return r of the identity (1 for a never-seen identity)."""
        return self.r.get(identity, 1.0)

    def expectations(self) -> dict[int, np.ndarray]:
        """Return p_exp per identity: P of its most recently written LTM segment (§2.6, F1)."""
        if self._expect is None:
            exp: dict[int, np.ndarray] = {}
            for seq in reversed(self.ltm):
                for s in reversed(seq.segments):
                    if not s.is_goal and s.identity not in exp:
                        exp[s.identity] = s.P
            self._expect = exp
        return self._expect

    def feeder_vector(self) -> np.ndarray | None:
        """Return G of the goal segment of the most recent sequence (VECTOR_GUIDED), or None."""
        return self.ltm[-1].segments[-1].G.copy() if self.ltm else None

    def sequence(self, uid: int) -> LTMSequence | None:
        """Return the LTM sequence with this uid, or None if it was forgotten."""
        for seq in self.ltm:
            if seq.uid == uid:
                return seq
        return None

    def tau(self, seg: Segment, tick: int) -> float:
        r"""Return τ of a segment at ``tick``: τ ← 1 + (τ − 1)(1 − α_τ) per tick since set."""
        if seg.tau == 1.0:
            return 1.0
        return 1.0 + (seg.tau - 1.0) * (1.0 - self.p.alpha_tau) ** max(0, tick - seg.tau_tick)

    # ---------------------------------------------------------------- eq. 12

    def _update(self, identity: int, d: float) -> float:
        r"""Apply eq. 12 (Rule A) or the running mean (Rule B) to r of the identity; return r.

        Rule A: r ← r·e^{−λd} if d > d_thr, else min(1, r + η).
        Rule B: n ← n + 1; r ← r + (o − r)/n with o = [d ≤ d_thr].
        """
        p = self.p
        r = self.r.get(identity, 1.0)
        confirmed = d <= p.d_thr
        if p.reliability_rule == "exp_linear":
            r = min(1.0, r + p.eta) if confirmed else r * math.exp(-p.lambda_ * d)
        else:
            n = self.n.get(identity, 1) + 1
            self.n[identity] = n
            r = r + ((1.0 if confirmed else 0.0) - r) / n
        r = min(1.0, max(0.0, r))
        self.r[identity] = r
        return r

    def on_encounter(self, identity: int, features, p_obs, hda_local, G, tick: int
                     ) -> EncounterResult:
        """Handle one encounter event: expectation check, eq. 12, t_ret, STM append.

        Parameters
        ----------
        identity : int
            Discrete identity (≥ 0) from the adaptive layer.
        features : (dim,) array
            Feature vector e (the CS prototype).
        p_obs : (2,) array
            Perceived landmark position in the PI frame.
        hda_local : (N_h,) array
            The local HDA set B (displacement since the previous stored event).
        G : (2,) array
            Robot position in the PI frame (global HDA decoded).
        tick : int
            Current tick; a repeated call with the same identity and tick is the same event.

        Returns
        -------
        EncounterResult
        """
        identity = int(identity)
        if identity < 0:
            raise ValueError("landmark identities are >= 0 (GOAL = -1 is reserved)")
        if self._last_event == (identity, int(tick)) and self._last_result is not None:
            return _replace(self._last_result, duplicate_event=True)
        p_obs = np.array(p_obs, dtype=float)
        new = identity not in self.r
        r_before = self.reliability(identity)
        expected = self.expectations().get(identity)
        d = None
        if new:
            self.r[identity] = 1.0  # first encounter: learning, o = 1 (Rule B: n = 1)
            self.n[identity] = 1
        if expected is not None:
            d = min(1.0, float(np.hypot(*(p_obs - expected))) / self.p.diagonal)
            r_after = self._update(identity, d)
        else:
            r_after = self.reliability(identity)
        self.t_ret[identity] = self.run
        if identity in self._approach:
            self._approach[identity] = True
        stored = not (self.stm and self.stm[-1].identity == identity)
        if stored:
            self.stm.append(Segment(identity, np.array(features, dtype=float),
                                    np.array(hda_local, dtype=float), np.array(G, dtype=float),
                                    p_obs, self.run, int(tick)))
        res = EncounterResult(identity, d, r_before, r_after, expected, new_identity=new,
                              stored=stored, violation=d is not None and d > self.p.d_thr,
                              low_confidence=(not new) and r_before < self.p.r_low)
        self._last_event, self._last_result = (identity, int(tick)), res
        return res

    def check_missing(self, position, tick: int, perceived: Iterable[int] = ()
                      ) -> list[EncounterResult]:
        """Revised missing-landmark check (F2-F4); call every tick except in FEEDER_APPROACH.

        For every identity with an expectation (F4), an approach starts when the robot comes
        within ``missing_radius·r_det`` of p_exp and ends when it leaves beyond
        ``r_det + hysteresis``. If the identity was not perceived during the approach (an
        encounter, or membership in ``perceived``, the identities whose hysteresis is still open),
        it is missing: d = 1 in eq. 12, at most once per identity per run (F3).

        Returns
        -------
        list of EncounterResult
            One per landmark found missing at this tick (``missing=True``).
        """
        pos = np.asarray(position, dtype=float)
        seen_now = set(int(i) for i in perceived)
        r_in = self.p.missing_radius * self.p.r_det
        r_out = self.p.r_det + self.p.hysteresis
        out = []
        for ident, pexp in self.expectations().items():
            dist = float(np.hypot(*(pos - pexp)))
            if ident in self._approach:
                if ident in seen_now:
                    self._approach[ident] = True
                if dist > r_out:
                    seen = self._approach.pop(ident)
                    if not seen and ident not in self._missing_fired:
                        self._missing_fired.add(ident)
                        r_before = self.reliability(ident)
                        r_after = self._update(ident, 1.0)
                        out.append(EncounterResult(ident, 1.0, r_before, r_after, pexp,
                                                   violation=True, missing=True))
            elif dist <= r_in:
                self._approach[ident] = ident in seen_now
        return out

    # ---------------------------------------------------------------- STM → LTM

    def on_goal(self, hda_local, G, tick: int) -> LTMSequence:
        """Feeder contact: append the goal segment, copy the STM into the LTM, clear the STM.

        The caller resets the local HDA B. The LTM keeps at most N_L sequences (FIFO).
        """
        G = np.array(G, dtype=float)
        self.stm.append(Segment(GOAL, None, np.array(hda_local, dtype=float), G, G.copy(),
                                self.run, int(tick)))
        seq = LTMSequence(self._next_uid, self.run, [_copy(s) for s in self.stm])
        self._next_uid += 1
        self.ltm.append(seq)
        while len(self.ltm) > self.p.N_L:
            self.ltm.popleft()
            self.forgotten += 1
        self.stm.clear()
        self._expect = None
        self._approach = {k: v for k, v in self._approach.items() if k in self.expectations()}
        return seq

    # ---------------------------------------------------------------- recall

    def recall(self, features, tick: int, chain: bool = True) -> list[Recalled]:
        r"""Match the features against the LTM: collectors, selection, chaining (§1.5, F6).

        Notes
        -----
        match m_lj = 1 − ‖e − e_lj‖₁/dim(e); collector c_lj = m_lj·τ_lj. Selected: m_lj > θ_sel
        (on the un-boosted match, F6) and c_lj ≥ ρ_WTA·max(c) over those; at most one segment per
        sequence (the highest c, ties to the later). With ``chain``, each selected (l, j) sets
        τ_{l,j+1} = τ_reset at this tick.
        """
        e = np.asarray(features, dtype=float)
        cand: list[Recalled] = []
        for seq in self.ltm:
            best = None
            for j, s in enumerate(seq.segments):
                if s.is_goal or s.e is None or s.e.shape != e.shape:
                    continue
                m = 1.0 - float(np.abs(e - s.e).sum()) / e.size
                if m <= self.p.theta_sel:
                    continue
                c = m * self.tau(s, tick)
                if best is None or c >= best.collector:
                    best = Recalled(seq.uid, j, s.identity, m, c)
            if best is not None:
                cand.append(best)
        if cand:
            cmax = max(c.collector for c in cand)
            cand = [c for c in cand if c.collector >= self.p.rho_WTA * cmax]
        if chain:
            for c in cand:
                seq = self.sequence(c.uid)
                if seq is not None and c.index + 1 < len(seq.segments):
                    nxt = seq.segments[c.index + 1]
                    nxt.tau, nxt.tau_tick = self.p.tau_reset, int(tick)
        self.last_recall = cand
        return cand

    # ---------------------------------------------------------------- paths and the answer

    def _goal_of(self, seq: LTMSequence, j: int, goal: int | None
                 ) -> tuple[LTMSequence, int] | None:
        """Find the goal segment for recalled (seq, j): the feeder, or a landmark identity."""
        if goal is None or goal == GOAL:
            g = len(seq.segments) - 1
            return (seq, g) if seq.segments[g].is_goal else None
        same = [g for g, s in enumerate(seq.segments) if s.identity == goal and g != j]
        if same:
            after = [g for g in same if g > j]
            return seq, (after[0] if after else same[-1])
        for other in reversed(self.ltm):
            if other.uid == seq.uid:
                continue
            idx = [g for g, s in enumerate(other.segments) if s.identity == goal]
            if idx:
                return other, idx[-1]
        return None

    def path(self, uid: int, j: int, goal: int | None = None
             ) -> tuple[np.ndarray, LTMSequence, int, bool] | None:
        """Return the path vector from recalled segment (uid, j) to the goal (F1, Fig. 3C).

        V = P_goal − P_j (P_goal = G for the feeder). When the goal lies on another sequence this
        is the path through the nest, recalled landmark → nest (−P_j) then nest → goal (+P_goal).

        Returns
        -------
        (V, goal sequence, goal index, through_nest) or None if no goal is found.
        """
        seq = self.sequence(uid)
        if seq is None:
            return None
        found = self._goal_of(seq, j, goal)
        if found is None:
            return None
        gseq, g = found
        through = gseq.uid != seq.uid
        v = -seq.segments[j].P + gseq.segments[g].P if through else (
            gseq.segments[g].P - seq.segments[j].P)
        return v, gseq, g, through

    def hda_path(self, uid: int, j: int, goal_uid: int, g: int) -> np.ndarray:
        """Literal HDA-set path between two stored segments (Fig. 3C; see :func:`hda_path`)."""
        a, b = self.sequence(uid), self.sequence(goal_uid)
        if a is None or b is None:
            raise KeyError("sequence forgotten")
        return hda_path([s.B for s in a.segments], j, [s.B for s in b.segments], g,
                        same=a.uid == b.uid)

    def memory_answer(self, recalled: Sequence[Recalled] | None = None, goal: int | None = None,
                      grid: AnswerGrid | None = None) -> MemoryAnswer:
        r"""Compute the memory answer of eqs. 1-10 for the recalled sequences.

        Parameters
        ----------
        recalled : list of Recalled, optional
            Defaults to the last :meth:`recall`.
        goal : int, optional
            Goal identity: the feeder (None) or a landmark (landmark-to-landmark query).
        grid : AnswerGrid, optional

        Notes
        -----
        Component i: V_i = [γ_i, ψ_i] from :meth:`path`, weight t_i/t_tot (t_i by ``t_ret_mode``;
        times the path's mean r with ``path_weight = "mean_r"``), variances f1(r_i), f2(r_i) of
        the recalled segment's identity. The target of MEMORY_GUIDED is
        T = ψ*·(cos γ*, sin γ*) − (displacement since the recall).
        """
        recalled = self.last_recall if recalled is None else recalled
        grid = grid or self.grid
        vecs, rs, ts, mean_r, meta = [], [], [], [], {k: [] for k in (
            "uid", "index", "goal_uid", "goal_index", "through_nest")}
        for rc in recalled:
            found = self.path(rc.uid, rc.index, goal)
            if found is None:
                continue
            v, gseq, g, through = found
            seq = self.sequence(rc.uid)
            ident = seq.segments[rc.index].identity
            vecs.append(v)
            rs.append(self.reliability(ident))
            ts.append(self.t_ret.get(ident, seq.acq_run) if self.p.t_ret_mode ==
                      "segment_last_seen" else seq.acq_run)
            on_path = (seq.segments[rc.index:g] if not through
                       else seq.segments[:rc.index + 1] + gseq.segments[:g])
            ids = [s.identity for s in on_path if not s.is_goal]
            mean_r.append(float(np.mean([self.reliability(i) for i in ids])) if ids else 1.0)
            for k, val in zip(meta, (rc.uid, rc.index, gseq.uid, g, through), strict=True):
                meta[k].append(val)
        comps = components_from(vecs, rs, ts, self.p,
                                mean_r if self.p.path_weight == "mean_r" else None, **meta)
        ans = answer_from(comps, grid)
        if ans.dominant is None:
            return ans
        c = comps[ans.dominant]
        nxt_id = nxt_pos = None
        if not c.through_nest:
            seq = self.sequence(c.uid)
            k = c.index + 1
            if k < c.goal_index and not seq.segments[k].is_goal:
                nxt_id, nxt_pos = seq.segments[k].identity, seq.segments[k].P.copy()
        return _replace(ans, next_identity=nxt_id, next_position=nxt_pos)

    def goal_vectors(self) -> dict[int, np.ndarray]:
        """Return L → feeder, G_goal − P_L, per identity, on the most recent goal sequence with L.

        This is the memory half of the §4.1 readout (F1: P_L is the perceived landmark).
        """
        out: dict[int, np.ndarray] = {}
        for seq in reversed(self.ltm):
            if not seq.segments[-1].is_goal:
                continue
            g = seq.segments[-1].G
            for s in reversed(seq.segments[:-1]):
                if s.identity not in out:
                    out[s.identity] = g - s.P
        return out

    def landmark_components(self, positions: dict[int, Any]) -> list[Component]:
        r"""Readout of §4.1: one component per landmark, V_L = x_L + (G_goal − P_L).

        ``positions`` maps identities to their current nest→L vectors; G_goal − P_L is taken on
        the most recent sequence containing L (:meth:`goal_vectors`); weight t_ret,L/Σ t_ret,
        variances f(r_L).
        """
        goal = self.goal_vectors()
        ids = [i for i in positions if i in goal]
        vecs = [np.asarray(positions[i], dtype=float) + goal[i] for i in ids]
        rs = [self.reliability(i) for i in ids]
        ts = [self.t_ret[i] for i in ids]
        return components_from(vecs, rs, ts, self.p, uid=ids)

    # ---------------------------------------------------------------- checkpoints

    def state(self) -> dict[str, Any]:
        """Return the whole memory as plain picklable data (dicts, lists, numbers, arrays)."""
        return {
            "params": self.p.model_dump(by_alias=True),
            "run": self.run,
            "stm": [s.to_dict() for s in self.stm],
            "ltm": [q.to_dict() for q in self.ltm],
            "next_uid": self._next_uid,
            "r": dict(self.r), "n": dict(self.n), "t_ret": dict(self.t_ret),
            "missing_fired": sorted(self._missing_fired),
            "approach": dict(self._approach),
            "last_event": self._last_event,
            "last_result": None if self._last_result is None else vars(self._last_result).copy(),
            "last_recall": [vars(c).copy() for c in self.last_recall],
            "forgotten": self.forgotten,
        }

    @classmethod
    def from_state(cls, state: dict[str, Any], params: MemoryParams | None = None
                   ) -> ContextualMemory:
        """Rebuild a memory from :meth:`state`, with ``params`` if given (else the saved ones).

        A checkpoint branched into other memory parameters passes the new ones.
        """
        m = cls(params if params is not None else MemoryParams.model_validate(state["params"]))
        m.run = int(state["run"])
        m.stm.extend(Segment.from_dict(s) for s in state["stm"])
        m.ltm.extend(LTMSequence.from_dict(q) for q in state["ltm"])
        m._next_uid = int(state["next_uid"])
        m.r = {int(k): float(v) for k, v in state["r"].items()}
        m.n = {int(k): int(v) for k, v in state["n"].items()}
        m.t_ret = {int(k): int(v) for k, v in state["t_ret"].items()}
        m._missing_fired = set(int(i) for i in state["missing_fired"])
        m._approach = {int(k): bool(v) for k, v in state["approach"].items()}
        m._last_event = None if state["last_event"] is None else tuple(state["last_event"])
        lr = state["last_result"]
        m._last_result = None if lr is None else EncounterResult(**lr)
        m.last_recall = [Recalled(**c) for c in state["last_recall"]]
        m.forgotten = int(state["forgotten"])
        return m


def _copy(s: Segment) -> Segment:
    return Segment.from_dict(s.to_dict())


def _replace(obj, **kw):
    import dataclasses

    return dataclasses.replace(obj, **kw)
