"""The modified Lévy search of docs/model.md §3.1 as a per-tick state machine (:class:`LevySearch`).

One class over one state (anchor, windows, flight, con), which every step reads and writes, so
it stays whole (some 450 lines); the flight-length law and the parameters are apart.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .flights import levy_lengths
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


class LevySearch:
    """The modified Lévy search of docs/model.md §3.1 as a per-tick state machine.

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

    # the search's state, (re)set by _clear (and restored by load_state)
    _active: bool
    _kind: Kind | None
    _theta: float
    _m: tuple[float, float] | None
    _anchor: tuple[float, float] | None
    _anchors: list[tuple[float, float, float, str]]
    _events: list[tuple[Any, float]]
    _n_anon: int
    _con: float
    _phase: str
    _t: float
    _t_window: float
    _t_transit: float
    _transit_timeout: float
    _windows: int
    _flight: dict[str, Any] | None

    def __init__(self, params: LevyParams | None = None,
                 rng: np.random.Generator | None = None) -> None:
        self.params = params if params is not None else LevyParams()
        self.rng = rng if rng is not None else np.random.default_rng()
        self.lc_started = 0  # low-confidence searches started this run (F5)
        self.timed_out = 0  # searches of this run that ended at T_search_max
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
    def events(self) -> list[tuple[Any, float]]:
        """The ``(identity, r)`` events con averages (current or last search), oldest first.

        Anonymous events have keys ``("#", n)``; the search's seed r* is the first event.
        """
        return list(self._events)

    @property
    def anchor(self) -> np.ndarray | None:
        """The current anchor i (PI frame), or None before the first search."""
        return None if self._anchor is None else np.array(self._anchor)

    @property
    def anchors(self) -> list[AnchorEvent]:
        """Anchor history of the current (or last) search, for the ``search anchors`` events."""
        return self.anchors_from(0)

    def anchors_from(self, start: int) -> list[AnchorEvent]:
        """Return the anchors from index ``start`` on (the new ones, asked every search tick)."""
        return [AnchorEvent(*a) for a in self._anchors[start:]]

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
        """θ (s) for a search of ``kind`` started with the violating landmark's r (model.md §3.1).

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
        """Start an episode: stop any search and reset the run's limits (F5, timeouts)."""
        self.stop()
        self.lc_started = 0
        self.timed_out = 0

    def start(
        self,
        anchor: Sequence[float] | np.ndarray,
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
            False, and nothing changes, when a search is already active (no nested searches),
            the run's low-confidence searches are used up (F5), or ``max_timeouts_per_run``
            of its searches have timed out.
        """
        if self._active:
            return False
        if (self.params.max_timeouts_per_run is not None
                and self.timed_out >= self.params.max_timeouts_per_run):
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
        position: Sequence[float] | np.ndarray,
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
            self.timed_out += 1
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
            if _dist(pos, self._i) <= p.arrive_tol:
                self._begin_window(pos)
            elif self._t_transit > self._transit_timeout:
                self._advance_anchor("unreachable")
                self._begin_window(pos)

        if self._phase == "transit":
            target = (self._i[0] - pos[0], self._i[1] - pos[1])
            self._t_transit += dt
        else:
            if confidence is not None:
                rs = [float(r) for r in np.ravel(confidence)]
                if rs:
                    self._add_events(rs, ids)
                    if self._con > p.eps:
                        return self._end(END_CONFIDENT)
            target = self._walk_target(pos, avoiding)
            self._t_window += dt
            if self._flight is not None:
                self._flight["t"] += dt
        self._t += dt
        return SearchCommand(
            phase=self._phase,
            target=np.array(target),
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
        self._kind = None
        self._theta = math.nan
        self._m = None
        self._anchor = None
        self._anchors = []
        self._events = []
        self._n_anon = 0
        self._con = math.nan
        self._phase = "idle"
        self._t = 0.0
        self._t_window = 0.0
        self._t_transit = 0.0
        self._transit_timeout = math.inf
        self._windows = 0
        self._flight = None

    @property
    def _i(self) -> tuple[float, float]:
        """The current anchor of the search (set from :meth:`start` on)."""
        assert self._anchor is not None, "no search was started"
        return self._anchor

    def _end(self, reason: str) -> SearchCommand:
        self._active = False
        self.last_ended = reason
        return SearchCommand("done", con=self._con, anchor=np.array(self._anchor), ended=reason)

    def _window_length(self) -> float:
        return self._theta if self.params.theta_reading == "dwell" else self.params.reach_window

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
        d = _dist(pos, self._i)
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
        x, y = self._i
        r = math.hypot(x, y)
        if r <= self.params.r_nest:
            self._anchor = self._m
            cause = "reset" if cause == "propagate" else cause
        else:
            s = min(self._anchor_step(), r) / r
            # landing exactly on the origin when the step covers the rest, so the next
            # window's check resets the anchor
            self._anchor = (0.0, 0.0) if s >= 1.0 else (x - s * x, y - s * y)
        self._anchors.append((self._t, self._i[0], self._i[1], cause))

    def _extent(self) -> float:
        """Return the walk's scale: 1, or θ / θ_ref under ``theta_reading="range"``."""
        p = self.params
        return self._theta / p.reach_theta_ref if p.theta_reading == "range" else 1.0

    def _draw_flight(self, pos: tuple[float, float]) -> None:
        p = self.params
        k = self._extent()
        length = levy_lengths(self.rng, None, p.mu, p.l_min, max(p.l_max * k, 2.0 * p.l_min))
        ax, ay = self._i
        if _dist(pos, self._i) > p.R_t * k:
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
        assert f is not None  # only asked of a current flight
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


def _dist(a: Sequence[float], b: Sequence[float]) -> float:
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

