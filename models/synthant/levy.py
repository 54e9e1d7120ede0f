r"""The modified Lévy-walk search of the contextual layer (spec §3), as a pure, engine-free core.

Nothing here knows about neurosim's engine: a module (``synthant.levy``, a later session) calls
:meth:`LevySearch.step` once per tick with plain numbers and forwards the
:class:`SearchCommand` (a target vector for the steering primitive and ready-made motor rates
``[forward, backward, left, right]`` for the arena's motor port).

Pieces
------
:func:`levy_lengths`
    Truncated inverse-power flight lengths, eq. 11 with the §3.2 inverse transform.
:func:`levy_cdf`, :func:`levy_median`, :func:`levy_mle_mu`
    The analytic distribution and the maximum-likelihood exponent, for the sanity tests of §4.
:func:`steer`, :func:`motor_rates`
    The steering primitive of §1.2 and its encoding on the arena's motor port.
:class:`LevySearch`
    The state machine of §3.1: dwell windows of length θ of a Lévy walk anchored at ``i``, the
    anchor propagating towards the nest (the PI origin) by Δ per window and resetting to the
    manipulation point ``m`` once it reaches the nest, until the running mean confidence ``con``
    exceeds ε; odour pre-empts it and ``T_search_max`` aborts it.

Decisions the spec leaves open (§10 asks for them to be explicit)
----------------------------------------------------------------
* **F5 is enforced here:** :meth:`LevySearch.start` refuses a second low-confidence search in the
  same run (call :meth:`LevySearch.new_run` at each episode start); missing-landmark searches are
  not limited here (F3, once per identity per run, is the expectation check's job).
* A violation during a search does not start a nested search (§3.1): ``start`` returns False
  while a search is active; the caller passes the encounter to ``step`` as usual.
* **Unreachable anchor:** a transit lasts at most ``max(transit_timeout_min,
  transit_timeout_factor · distance / v0)``; on timeout the anchor is abandoned without a dwell
  window and propagates as if its window had ended (cause ``"unreachable"`` in :attr:`anchors`).
  An anchor inside an obstacle would otherwise hold the tethered walk against it forever.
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
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from pydantic import Field, NonNegativeFloat, PositiveFloat, model_validator

from neurosim.types.base import Params

from .sensors import wrap_angle

Kind = Literal["missing", "low_confidence"]

#: reasons a search ends, as reported in :attr:`SearchCommand.ended`
END_CONFIDENT, END_ODOUR, END_TIMEOUT, END_WINDOW_CAP = (
    "confident", "odour", "timeout", "window_cap")


# --------------------------------------------------------------------------- distribution


def levy_lengths(
    rng: np.random.Generator,
    n: int | None = None,
    mu: float = 2.0,
    l_min: float = 0.05,
    l_max: float = 1.5,
) -> np.ndarray | float:
    r"""Draw flight lengths from the truncated power law of eq. 11.

    Notes
    -----
    P(l) ∝ l^{−μ} on [l_min, l_max]; by inverse transform with u ~ U(0, 1) (spec §3.2)::

        l = l_min · (1 − u·(1 − (l_min/l_max)^{μ−1}))^{−1/(μ−1)}

    which is l = l_min / (1 − u·(1 − l_min/l_max)) for μ = 2. μ = 1 (which the truncation makes
    normalisable) is log-uniform, l = l_min·(l_max/l_min)^u.

    Parameters
    ----------
    rng : numpy.random.Generator
        The random stream (one uniform per length).
    n : int, optional
        Number of lengths; ``None`` returns one float.
    mu, l_min, l_max : float
        Exponent (1 ≤ μ ≤ 3 in the paper) and truncation (m), 0 < l_min < l_max.

    Returns
    -------
    numpy.ndarray or float
        Lengths in [l_min, l_max] (m).
    """
    if not 0.0 < l_min < l_max:
        raise ValueError(f"need 0 < l_min < l_max, got {l_min}, {l_max}")
    u = rng.random(n)
    if mu == 1.0:
        out = l_min * (l_max / l_min) ** u
    else:
        k = mu - 1.0
        out = l_min * (1.0 - u * (1.0 - (l_min / l_max) ** k)) ** (-1.0 / k)
    # rounding can put u ~ 1 a hair outside the support
    out = np.clip(out, l_min, l_max)
    return float(out) if n is None else out


def levy_cdf(x, mu: float = 2.0, l_min: float = 0.05, l_max: float = 1.5):
    r"""Return the CDF of the truncated power law.

    F(x) = (l_min^{1−μ} − x^{1−μ}) / (l_min^{1−μ} − l_max^{1−μ}); for μ = 1,
    F(x) = ln(x/l_min) / ln(l_max/l_min). Clipped to [0, 1] outside the support.
    """
    x = np.clip(np.asarray(x, dtype=float), l_min, l_max)
    if mu == 1.0:
        return np.log(x / l_min) / math.log(l_max / l_min)
    s = 1.0 - mu
    return (l_min**s - x**s) / (l_min**s - l_max**s)


def levy_median(mu: float = 2.0, l_min: float = 0.05, l_max: float = 1.5) -> float:
    """Median of the truncated power law: the inverse transform at u = 1/2 (0.0968 m by default)."""
    if mu == 1.0:
        return l_min * math.sqrt(l_max / l_min)
    k = mu - 1.0
    return l_min * (1.0 - 0.5 * (1.0 - (l_min / l_max) ** k)) ** (-1.0 / k)


def levy_fisher_information(mu: float = 2.0, l_min: float = 0.05, l_max: float = 1.5) -> float:
    r"""Fisher information of μ per draw: Var[ln l] (the law is an exponential family in ln l).

    I(μ) = −d²/dμ² ln Z(μ), Z(μ) = ∫ l^{−μ} dl over [l_min, l_max]; the s.e. of the MLE on n
    draws is 1/√(n·I). Untruncated, I = 1/(μ−1)²; the truncation lowers it.
    """
    a, b = math.log(l_min), math.log(l_max)
    if mu == 1.0:
        return (b - a) ** 2 / 12.0  # ln l is uniform
    k = mu - 1.0
    # ln Z = −ln k + ln(e^{−k a} − e^{−k b}); its second derivative in k, with D = b − a
    d = b - a
    return 1.0 / k**2 - d**2 * math.exp(-k * d) / (1.0 - math.exp(-k * d)) ** 2


def levy_mle_mu(samples, l_min: float = 0.05, l_max: float = 1.5) -> float:
    r"""Maximum-likelihood μ of the truncated power law with known bounds.

    Solves d/dμ [−n ln Z(μ) − μ Σ ln l] = 0, i.e. E_μ[ln l] = mean(ln l), by bracketing in
    μ ∈ (1 + 1e-9, 10). E_μ[ln l] decreases monotonically in μ.
    """
    from scipy.optimize import brentq

    target = float(np.mean(np.log(np.asarray(samples, dtype=float))))
    a, b = math.log(l_min), math.log(l_max)

    def mean_log(mu: float) -> float:
        k = mu - 1.0
        if abs(k) < 1e-9:
            return 0.5 * (a + b)
        # E[ln l] = −d ln Z / dμ with Z = (e^{−k a} − e^{−k b}) / k
        ea, eb = math.exp(-k * a), math.exp(-k * b)
        return (a * ea - b * eb) / (ea - eb) + 1.0 / k

    return float(brentq(lambda m: mean_log(m) - target, 1.0 + 1e-6, 10.0, xtol=1e-12))


# --------------------------------------------------------------------------- steering


def steer(target, heading: float, v0: float = 0.15, omega_max: float = 2.0) -> tuple[float, float]:
    r"""Steer towards a target vector: the steering primitive of spec §1.2.

    Notes
    -----
    ::

        e = wrap(atan2(T_y, T_x) − θ_c),   ω = ω_max·sin e,   v = v0·max(0.2, cos e)

    Parameters
    ----------
    target : array_like
        T = (T_x, T_y) in the PI frame, relative to the current position (m).
    heading : float
        Compass heading θ_c (rad).
    v0, omega_max : float
        Cruise speed (m/s) and turn rate (rad/s).

    Returns
    -------
    (v, omega) : tuple of float
        Speed (m/s) and turn rate (rad/s, + counter-clockwise). A zero target gives (0, 0):
        it has no direction, so there is nothing to steer for.
    """
    tx, ty = float(target[0]), float(target[1])
    if tx == 0.0 and ty == 0.0:
        return 0.0, 0.0
    e = float(wrap_angle(float(math.atan2(ty, tx) - heading)))
    return v0 * max(0.2, math.cos(e)), omega_max * math.sin(e)


def motor_rates(v: float, omega: float, v_max: float = 0.15, omega_max: float = 2.0) -> np.ndarray:
    """Encode (v, ω) on the arena's motor port ``[forward, backward, left, right]`` in [0, 1].

    The arena computes v = v_max (f − b) and ω = ω_max (l − r), so each sign goes on its own
    rate and the other is 0.
    """
    f, w = v / v_max, omega / omega_max
    return np.clip(np.array([f, -f, w, -w]), 0.0, 1.0)


# --------------------------------------------------------------------------- parameters


class LevyParams(Params):
    """Parameters of the modified Lévy search (spec §3, §10; defaults from the spec).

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
    v0, omega_max : float
        Cruise speed (m/s) and turn rate (rad/s) of the steering primitive.
    v_max : float
        The arena's ``motor.v_max`` (m/s), to encode v as a forward rate.
    max_lc_per_run : int
        F5: at most one low-confidence search per run (0 disables them, a large value lifts F5).
    lc_max_windows : int, optional
        F5's extra option: end a low-confidence search after this many windows (``None``: off).
    con_mode : {"events", "distinct"}
        con over all encounter events (§3.1) or over distinct identities, each with its latest
        r (F5's option; needs ``ids`` in :meth:`LevySearch.step`).
    theta_fixed : float, optional
        Experiment (b) (§4.2): every search uses this θ (s) whatever its kind and the
        violating landmark's r; ``None`` (default) uses θ_miss / θ_lc as above. An explicit
        ``theta`` passed to :meth:`LevySearch.start` still wins.
    theta_reading : {"dwell", "reach"}
        How θ acts (module notes): dwell time per anchor (§3.1), or anchor step per window.
    reach_window, reach_theta_ref : float
        Under ``reach``: window length (s) and the θ at which the anchor step is Δ.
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
    omega_max: PositiveFloat = 2.0
    v_max: PositiveFloat = 0.15
    max_lc_per_run: int = Field(1, ge=0)
    lc_max_windows: int | None = Field(None, ge=1)
    con_mode: Literal["events", "distinct"] = "events"
    theta_fixed: PositiveFloat | None = None
    theta_reading: Literal["dwell", "reach"] = "dwell"
    reach_window: PositiveFloat = 8.0
    reach_theta_ref: PositiveFloat = 8.0

    @model_validator(mode="after")
    def _check(self) -> LevyParams:
        if self.l_min >= self.l_max:
            raise ValueError(f"l_min ({self.l_min}) must be below l_max ({self.l_max})")
        return self


# --------------------------------------------------------------------------- state machine


@dataclass
class SearchCommand:
    """What the search wants this tick.

    Attributes
    ----------
    phase : {"idle", "transit", "walk", "done"}
        ``done`` on the tick the search ends (then ``ended`` says why), ``idle`` when inactive.
    target : numpy.ndarray
        Target vector T (PI frame, relative to the position, m) for the steering primitive;
        zero when idle or done.
    v, omega : float
        The steering primitive's output for ``target`` (m/s, rad/s).
    motor : numpy.ndarray
        ``[forward, backward, left, right]`` rates for the arena's motor port.
    con : float
        Running mean confidence (NaN when idle).
    anchor : numpy.ndarray or None
        The current anchor i (PI frame).
    ended : str or None
        ``"confident"``, ``"odour"``, ``"timeout"`` or ``"window_cap"`` on the ending tick.
    """

    phase: str
    target: np.ndarray = field(default_factory=lambda: np.zeros(2))
    v: float = 0.0
    omega: float = 0.0
    motor: np.ndarray = field(default_factory=lambda: np.zeros(4))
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


class LevySearch:
    """The modified Lévy search of spec §3.1 as a per-tick state machine.

    Parameters
    ----------
    params : LevyParams
        Parameters (spec defaults).
    rng : numpy.random.Generator
        Stream for flight lengths and directions (two uniforms per flight).

    Notes
    -----
    Per search::

        θ   = θ_miss (missing) | max(θ_floor, θ_lc·(1 − r*/r_low)) (low confidence)
        con = mean(events), events seeded with r* (the violating landmark's updated r)
        i   = m
        repeat until con > ε:
            transit to i if |pos − i| > arrive_tol (no con updates; times out)
            dwell θ seconds in a Lévy walk anchored at i, appending each encounter's r to events
            i = m if |i| ≤ r_nest else i − min(Δ, |i|)·i/|i|          (nest = PI origin)

    Odour pre-empts the search at any time; ``T_search_max`` aborts it.
    """

    def __init__(self, params: LevyParams | None = None, rng: np.random.Generator | None = None):
        self.params = params if params is not None else LevyParams()
        self.rng = rng if rng is not None else np.random.default_rng()
        self.lc_started = 0  # low-confidence searches started this run (F5)
        self.searches = 0  # searches started since construction
        self.last_ended: str | None = None
        self._clear()

    # ------------------------------------------------------------------ public API

    @property
    def active(self) -> bool:
        """Whether a search is running."""
        return self._active

    @property
    def con(self) -> float:
        """Running mean confidence of the current (or last) search."""
        return self._con

    @property
    def anchor(self) -> np.ndarray | None:
        """The current anchor i (PI frame), or None before the first search."""
        return None if self._anchor is None else np.array(self._anchor)

    @property
    def anchors(self) -> list[AnchorEvent]:
        """Anchor history of the current (or last) search, for the ``search anchors`` events."""
        return [AnchorEvent(*a) for a in self._anchors]

    @property
    def theta(self) -> float:
        """θ of the current (or last) search (s)."""
        return self._theta

    @property
    def phase(self) -> str:
        """``"transit"`` or ``"walk"`` while active, else ``"idle"``."""
        return self._phase if self._active else "idle"

    @property
    def flight(self) -> dict[str, Any] | None:
        """The current flight (start, target, length, direction, leg, t), or None."""
        return None if self._flight is None else dict(self._flight)

    def theta_for(self, kind: Kind, confidence: float) -> float:
        """θ (s) for a search of ``kind`` started with the violating landmark's r (spec §3.1).

        "High for a missing landmark, and linearly decreasing with the confidence in the
        landmark" for a low-confidence one: θ_lc·(1 − r/r_low), at least θ_floor.
        ``theta_fixed``, when set, replaces both (experiment (b)).
        """
        p = self.params
        if kind not in ("missing", "low_confidence"):
            raise ValueError(f"unknown search kind {kind!r}")
        if p.theta_fixed is not None:
            return p.theta_fixed
        if kind == "missing":
            return p.theta_miss
        return max(p.theta_floor, p.theta_lc * (1.0 - confidence / p.r_low))

    def new_run(self) -> None:
        """Start of an episode: stop any search and re-allow one low-confidence search (F5)."""
        self.stop()
        self.lc_started = 0

    def start(
        self,
        anchor,
        kind: Kind,
        confidence: float,
        *,
        landmark: Any = None,
        theta: float | None = None,
    ) -> bool:
        """Start a search at the manipulation point.

        Parameters
        ----------
        anchor : array_like
            Manipulation point m (PI frame, nest at the origin): the robot's position when the
            violation happened.
        kind : {"missing", "low_confidence"}
            The violation.
        confidence : float
            r of the violating landmark after its eq.-12 update; seeds con.
        landmark : hashable, optional
            Its identity (used by ``con_mode="distinct"``).
        theta : float, optional
            Fixed θ (s), overriding :meth:`theta_for` (experiment (b) uses 4, 8, 16 s).

        Returns
        -------
        bool
            False, and nothing changes, when a search is already active (no nested searches)
            or the run's low-confidence searches are used up (F5).
        """
        if self._active:
            return False
        if kind == "low_confidence" and self.lc_started >= self.params.max_lc_per_run:
            return False
        th = self.theta_for(kind, confidence) if theta is None else float(theta)
        if th <= 0.0:
            raise ValueError(f"theta must be positive, got {th}")
        self._clear()
        self._active = True
        self._kind = kind
        self._theta = th
        m = (float(anchor[0]), float(anchor[1]))
        self._m = m
        self._anchor = m
        self._anchors.append((0.0, m[0], m[1], "start"))
        self._add_events([confidence], [landmark] if landmark is not None else None)
        # the first window starts on the first tick, from wherever the robot is then
        self._phase = "pending"
        if kind == "low_confidence":
            self.lc_started += 1
        self.searches += 1
        return True

    def stop(self) -> None:
        """End the search without a reason (episode end, or the caller's own arbitration)."""
        self._active = False

    def step(
        self,
        position,
        heading: float,
        confidence: float | Sequence[float] | None = None,
        odour_detected: bool = False,
        dt: float = 1.0 / 30.0,
        *,
        ids: Sequence[Any] | None = None,
        avoiding: bool = False,
    ) -> SearchCommand:
        """Advance the search by one tick.

        Parameters
        ----------
        position : array_like
            Robot position (PI frame, m).
        heading : float
            Compass heading θ_c (rad).
        confidence : float or sequence of float, optional
            Post-update reliabilities r of this tick's encounter events (none: ``None`` or
            empty). They enter con only during a walk window.
        odour_detected : bool
            Odour ≥ C_det: FEEDER_APPROACH pre-empts the search, which ends (``"odour"``).
        dt : float
            Tick length (s).
        ids : sequence, optional
            Identities of the encounters, parallel to ``confidence`` (``con_mode="distinct"``).
        avoiding : bool
            AVOID fired this tick: the current flight is truncated (§3.2) and the command is
            moot (AVOID overrides it); a new flight is drawn on the next tick without AVOID.

        Returns
        -------
        SearchCommand
        """
        if not self._active:
            return SearchCommand("idle")
        p = self.params
        pos = (float(position[0]), float(position[1]))
        if odour_detected:
            return self._end(END_ODOUR)
        if self._t > p.T_search_max:
            return self._end(END_TIMEOUT)
        if self._con > p.eps:  # a search seeded above ε (or one left there) ends at once
            return self._end(END_CONFIDENT)

        if self._phase == "pending":
            self._begin_window(pos)
        elif self._phase == "walk" and self._t_window > self._window_length():
            # the window is over (``while t <= θ``): propagate the anchor
            self._windows += 1
            if (self._kind == "low_confidence" and p.lc_max_windows is not None
                    and self._windows >= p.lc_max_windows):
                return self._end(END_WINDOW_CAP)
            self._advance_anchor("propagate")
            self._begin_window(pos)

        if self._phase == "transit":
            if _dist(pos, self._anchor) <= p.arrive_tol:
                self._begin_window(pos)
            elif self._t_transit > self._transit_timeout:
                self._advance_anchor("unreachable")
                self._begin_window(pos)

        if self._phase == "transit":
            target = (self._anchor[0] - pos[0], self._anchor[1] - pos[1])
            self._t_transit += dt
        else:
            if confidence is not None:
                scalar = np.ndim(confidence) == 0
                rs = [float(confidence)] if scalar else [float(r) for r in confidence]
                if rs:
                    self._add_events(rs, ids)
                    if self._con > p.eps:
                        return self._end(END_CONFIDENT)
            target = self._walk_target(pos, avoiding)
            self._t_window += dt
            if self._flight is not None:
                self._flight["t"] += dt
        self._t += dt
        v, w = steer(target, heading, p.v0, p.omega_max)
        return SearchCommand(
            phase=self._phase,
            target=np.array(target),
            v=v,
            omega=w,
            motor=motor_rates(v, w, p.v_max, p.omega_max),
            con=self._con,
            anchor=np.array(self._anchor),
        )

    # ------------------------------------------------------------------ checkpoints

    def state(self) -> dict[str, Any]:
        """Plain, picklable snapshot: parameters, every field and the random stream's state."""
        return {
            "params": self.params.model_dump(),
            "rng": self.rng.bit_generator.state,
            "fields": {k: _plain(v) for k, v in self.__dict__.items()
                       if k not in ("params", "rng")},
        }

    def load_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`state` snapshot in place (the rng keeps its object, takes the state).

        The parameters are *not* restored: the receiver keeps its own, so a checkpoint can be
        continued with other search parameters (experiment (b) branches one checkpoint into
        several θ; ``neurosim run --restore CKPT --set ...``). A search active in the snapshot
        keeps the θ it started with. :meth:`from_state` rebuilds with the saved parameters.
        """
        self.rng.bit_generator.state = state["rng"]
        for k, v in state["fields"].items():
            setattr(self, k, _plain(v))

    @classmethod
    def from_state(
        cls, state: dict[str, Any], rng: np.random.Generator | None = None
    ) -> LevySearch:
        """Rebuild from a :meth:`state` snapshot; a new generator of the saved kind if none."""
        if rng is None:
            bitgen = getattr(np.random, state["rng"]["bit_generator"])()
            rng = np.random.Generator(bitgen)
        obj = cls(LevyParams(**state["params"]), rng)
        obj.load_state(state)
        return obj

    # ------------------------------------------------------------------ internals

    def _clear(self) -> None:
        self._active = False
        self._kind: str | None = None
        self._theta = math.nan
        self._m: tuple[float, float] | None = None
        self._anchor: tuple[float, float] | None = None
        self._anchors: list[tuple[float, float, float, str]] = []
        self._events: list[tuple[Any, float]] = []
        self._n_anon = 0
        self._con = math.nan
        self._phase = "idle"
        self._t = 0.0
        self._t_window = 0.0
        self._t_transit = 0.0
        self._transit_timeout = math.inf
        self._windows = 0
        self._flight: dict[str, Any] | None = None

    def _end(self, reason: str) -> SearchCommand:
        self._active = False
        self.last_ended = reason
        return SearchCommand("done", con=self._con, anchor=np.array(self._anchor), ended=reason)

    def _window_length(self) -> float:
        return self.params.reach_window if self.params.theta_reading == "reach" else self._theta

    def _anchor_step(self) -> float:
        p = self.params
        if p.theta_reading == "reach":
            return p.Delta * self._theta / p.reach_theta_ref
        return p.Delta

    def _add_events(self, rs: Sequence[float], ids: Sequence[Any] | None) -> None:
        for k, r in enumerate(rs):
            key = ids[k] if ids is not None and k < len(ids) and ids[k] is not None else None
            if key is None:  # anonymous events always count on their own
                key = ("#", self._n_anon)
                self._n_anon += 1
            self._events.append((key, float(r)))
        if self.params.con_mode == "distinct":
            latest = {key: r for key, r in self._events}  # later events overwrite
            self._con = sum(latest.values()) / len(latest)
        else:
            self._con = sum(r for _, r in self._events) / len(self._events)

    def _begin_window(self, pos: tuple[float, float]) -> None:
        """Top of §3.1's outer loop: transit to i if it is far, else start a dwell window."""
        p = self.params
        d = _dist(pos, self._anchor)
        self._flight = None
        if d > p.arrive_tol:
            self._phase = "transit"
            self._t_transit = 0.0
            self._transit_timeout = max(p.transit_timeout_min, p.transit_timeout_factor * d / p.v0)
        else:
            self._phase = "walk"
            self._t_window = 0.0

    def _advance_anchor(self, cause: str) -> None:
        """§3.1: reset to m at the nest, else step min(Δ, |i|) towards the nest (PI origin)."""
        x, y = self._anchor
        r = math.hypot(x, y)
        if r <= self.params.r_nest:
            self._anchor = self._m
            cause = "reset" if cause == "propagate" else cause
        else:
            s = min(self._anchor_step(), r) / r
            # landing exactly on the origin when the step covers the rest, so the next
            # window's check resets the anchor
            self._anchor = (0.0, 0.0) if s >= 1.0 else (x - s * x, y - s * y)
        self._anchors.append((self._t, self._anchor[0], self._anchor[1], cause))

    def _draw_flight(self, pos: tuple[float, float]) -> None:
        p = self.params
        length = levy_lengths(self.rng, None, p.mu, p.l_min, p.l_max)
        ax, ay = self._anchor
        if _dist(pos, self._anchor) > p.R_t:
            # the tether keeps the walk "from i": head back within ±45° of the bearing to i
            half = math.radians(p.tether_half_angle_deg)
            phi = math.atan2(ay - pos[1], ax - pos[0]) + self.rng.uniform(-half, half)
        else:
            phi = self.rng.uniform(0.0, 2.0 * math.pi)
        ux, uy = math.cos(phi), math.sin(phi)
        if p.levy_mode == "loop":
            start, target, leg = (ax, ay), (ax + 0.5 * length * ux, ay + 0.5 * length * uy), "out"
        else:
            start, target, leg = pos, (pos[0] + length * ux, pos[1] + length * uy), "straight"
        self._flight = {"start": start, "target": target, "length": length, "direction": phi,
                        "leg": leg, "t": 0.0}

    def _flight_done(self, pos: tuple[float, float]) -> bool:
        p = self.params
        f = self._flight
        leg_length = f["length"] if f["leg"] == "straight" else 0.5 * f["length"]
        if f["t"] > p.flight_timeout_factor * leg_length / p.v0 + p.flight_timeout_extra:
            return True
        if _dist(pos, f["target"]) <= p.flight_tol:
            return True
        return f["leg"] == "straight" and _dist(pos, f["start"]) >= f["length"]

    def _walk_target(self, pos: tuple[float, float], avoiding: bool) -> tuple[float, float]:
        if avoiding:
            self._flight = None  # truncated; AVOID steers this tick
        else:
            if self._flight is not None and self._flight_done(pos):
                f = self._flight
                if f["leg"] == "out":  # loop: the excursion returns to the anchor
                    self._flight = {**f, "start": f["target"], "target": self._anchor,
                                    "leg": "back", "t": 0.0}
                else:
                    self._flight = None
            if self._flight is None:
                self._draw_flight(pos)
        if self._flight is None:
            return (0.0, 0.0)
        tx, ty = self._flight["target"]
        return (tx - pos[0], ty - pos[1])


def _dist(a, b) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def _plain(v: Any) -> Any:
    """Copy a field so the snapshot shares nothing mutable (values are tuples and floats)."""
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, dict):
        return dict(v)
    if isinstance(v, list):
        return list(v)
    return v

