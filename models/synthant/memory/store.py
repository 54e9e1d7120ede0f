"""The contextual memory: STM, LTM, reliability, recall with chaining, the answer (model.md §1.5).

One class over one state: its operations (events, the missing check, recall, paths, answer,
checkpoints) all read and write the same tables, so it stays whole (some 450 lines); the
stored records (:mod:`.records`) and the mixture of eqs. 1-10 (:mod:`.mixture`) are apart.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .distances import distances
from .mixture import AnswerGrid, Component, MemoryAnswer, answer_from, components_from
from .params import MemoryParams
from .records import GOAL, EncounterResult, LTMSequence, Recalled, Segment, hda_path


class ContextualMemory:
    """STM, LTM, per-identity reliability, recall with chaining, memory answer (model.md §1.5, §2).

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
        # the same p_exp as rows of one array, and the buffer of check_missing's distances
        self._expect_ids: list[int] = []
        self._expect_xy = np.zeros((0, 2))
        self._dist = np.zeros(0)
        self._mean_r: tuple[tuple[float, ...], float] = ((), 1.0)  # r values -> their mean
        self._missing_fired: set[int] = set()  # F3: identities reported missing this run
        self._confirmed: set[int] = set()  # identities confirmed this run (``confirm: per_run``)
        self._missing_r: dict[int, float] = {}  # r before this run's missing verdict, per id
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
        self._confirmed.clear()
        self._missing_r.clear()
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

    def mean_r(self) -> float:
        """Return the mean r of the identities seen so far (1 if none), as ``np.mean`` gives it.

        Asked every tick (the ``confidence`` port) and changed by few ticks, so the mean is
        kept with the values it was taken over and taken again only when they differ.
        """
        values = tuple(self.r.values())
        if values != self._mean_r[0]:
            self._mean_r = (values, float(np.mean(values)) if values else 1.0)
        return self._mean_r[1]

    def expectations(self) -> dict[int, np.ndarray]:
        """Return p_exp per identity: P of its most recently written LTM segment (§2.6, F1)."""
        if self._expect is None:
            exp: dict[int, np.ndarray] = {}
            for seq in reversed(self.ltm):
                for s in reversed(seq.segments):
                    if not s.is_goal and s.identity not in exp:
                        exp[s.identity] = s.P
            self._expect = exp
            self._expect_ids = list(exp)
            self._expect_xy = np.array(list(exp.values()), dtype=float).reshape(-1, 2)
            self._dist = np.zeros(len(exp))
        return self._expect

    def feeder_vector(self) -> np.ndarray | None:
        """Return G of the goal segment of the most recent sequence (VECTOR_GUIDED), or None."""
        g = self.feeder_xy()
        return None if g is None else np.array(g)

    def feeder_xy(self) -> tuple[float, float] | None:
        """:meth:`feeder_vector` as two floats (read every tick: no array is made for it)."""
        if not self.ltm:
            return None
        x, y = self.ltm[-1].segments[-1].G.tolist()
        return x, y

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

        Rule A: r ← r·e^{−λd} if d > d_thr, else min(1, r + η); with ``confirm: per_run`` only
        the first confirmation of the identity in the run adds η.
        Rule B: n ← n + 1; r ← r + (o − r)/n with o = [d ≤ d_thr].
        """
        p = self.p
        r = self.r.get(identity, 1.0)
        confirmed = d <= p.d_thr
        if p.reliability_rule == "exp_linear":
            if not confirmed:
                r = r * math.exp(-p.lambda_ * d)
            elif p.confirm == "per_encounter" or identity not in self._confirmed:
                r = min(1.0, r + p.eta)
                self._confirmed.add(identity)
        else:
            n = self.n.get(identity, 1) + 1
            self.n[identity] = n
            r = r + ((1.0 if confirmed else 0.0) - r) / n
        r = min(1.0, max(0.0, r))
        self.r[identity] = r
        return r

    def on_encounter(self, identity: int, features: ArrayLike, p_obs: ArrayLike,
                     hda_local: ArrayLike, G: ArrayLike, tick: int) -> EncounterResult:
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
            return replace(self._last_result, duplicate_event=True)
        p_obs = np.array(p_obs, dtype=float)
        new = identity not in self.r
        r_before = self.reliability(identity)
        expected = self.expectations().get(identity)
        d = None
        if new:
            self.r[identity] = 1.0  # first encounter: learning, o = 1 (Rule B: n = 1)
            self.n[identity] = 1
        retracted = False
        if expected is not None:
            d = min(1.0, float(np.hypot(*(p_obs - expected))) / self.p.diagonal)
            if d <= self.p.d_thr and identity in self._missing_r:
                # found where memory expects it after all (e.g. its hue channel was blocked
                # while the robot passed): a landmark does not move within a run, so this
                # run's missing verdict was wrong and its decay is undone
                self.r[identity] = self._missing_r.pop(identity)
                retracted = True
        r_seen = self.reliability(identity)  # what the landmark is trusted at as it is seen
        if d is not None:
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
                              low_confidence=(not new) and r_seen < self.p.r_low,
                              retracted=retracted)
        self._last_event, self._last_result = (identity, int(tick)), res
        return res

    def check_missing(self, position: Sequence[float] | np.ndarray, tick: int,
                      perceived: Iterable[int] = (), odour: bool = False
                      ) -> list[EncounterResult]:
        """Revised missing-landmark check (F2-F4); call every tick.

        For every identity with an expectation (F4), an approach starts when the robot comes
        within ``missing_radius·r_det`` of p_exp and ends when it leaves beyond
        ``r_det + hysteresis``. If the identity was not perceived during the approach (an
        encounter, or membership in ``perceived``, the identities whose hysteresis is still open),
        it is missing: d = 1 in eq. 12, at most once per identity per run (F3). In
        FEEDER_APPROACH (``odour``) no approach starts (F2); one already open is judged as
        anywhere else (``missing_in_odour: resolve``) or waits for the odour to go (``pause``).

        Returns
        -------
        list of EncounterResult
            One per landmark found missing at this tick (``missing=True``).
        """
        expect = self.expectations()
        if not expect or (odour and (self.p.missing_in_odour == "pause" or not self._approach)):
            return []
        seen_now = set(int(i) for i in perceived)
        r_in = self.p.missing_radius * self.p.r_det
        r_out = self.p.r_det + self.p.hysteresis
        # |position - p_exp| of every expectation in one call, into the buffer made with them
        distances(float(position[0]), float(position[1]), self._expect_xy, self._dist)
        dists = self._dist.tolist()
        out = []
        for ident, dist in zip(self._expect_ids, dists, strict=True):
            pexp = expect[ident]
            if ident in self._approach:
                if ident in seen_now:
                    self._approach[ident] = True
                if dist > r_out:
                    seen = self._approach.pop(ident)
                    # one confirmed this run is where memory expects it: not missing
                    if not (seen or ident in self._missing_fired or ident in self._confirmed):
                        self._missing_fired.add(ident)
                        r_before = self.reliability(ident)
                        self._missing_r[ident] = r_before
                        r_after = self._update(ident, 1.0)
                        out.append(EncounterResult(ident, 1.0, r_before, r_after, pexp,
                                                   violation=True, missing=True))
            elif dist <= r_in and not odour:
                self._approach[ident] = ident in seen_now
        return out

    # ---------------------------------------------------------------- STM → LTM

    def on_goal(self, hda_local: ArrayLike, G: ArrayLike, tick: int) -> LTMSequence:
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

    def recall(self, features: ArrayLike, tick: int, chain: bool = True) -> list[Recalled]:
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
            for rc in cand:
                chained = self.sequence(rc.uid)
                if chained is not None and rc.index + 1 < len(chained.segments):
                    nxt = chained.segments[rc.index + 1]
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
        vecs: list[np.ndarray] = []
        rs: list[float] = []
        ts: list[int] = []
        mean_r: list[float] = []
        meta: dict[str, list[Any]] = {k: [] for k in (
            "uid", "index", "goal_uid", "goal_index", "through_nest")}
        for rc in recalled:
            found = self.path(rc.uid, rc.index, goal)
            if found is None:
                continue
            v, gseq, g, through = found
            seq = self.sequence(rc.uid)
            assert seq is not None  # path() found it
            ident = seq.segments[rc.index].identity
            vecs.append(v)
            rs.append(self.reliability(ident))
            ts.append(self.t_ret.get(ident, seq.acq_run) if self.p.t_ret_mode ==
                      "segment_last_seen" else seq.acq_run)
            on_path = (seq.segments[rc.index:g] if not through
                       else seq.segments[:rc.index + 1] + gseq.segments[:g])
            ids = [s.identity for s in on_path if not s.is_goal]
            mean_r.append(float(np.mean([self.reliability(i) for i in ids])) if ids else 1.0)
            for key, val in zip(meta, (rc.uid, rc.index, gseq.uid, g, through), strict=True):
                meta[key].append(val)
        comps = components_from(vecs, rs, ts, self.p,
                                mean_r if self.p.path_weight == "mean_r" else None, **meta)
        ans = answer_from(comps, grid)
        if ans.dominant is None:
            return ans
        c = comps[ans.dominant]
        nxt_id = nxt_pos = None
        if not c.through_nest:
            seq = self.sequence(c.uid)
            assert seq is not None  # the answer was just computed from it
            k = c.index + 1
            if k < c.goal_index and not seq.segments[k].is_goal:
                nxt_id, nxt_pos = seq.segments[k].identity, seq.segments[k].P.copy()
        return replace(ans, next_identity=nxt_id, next_position=nxt_pos)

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
            "confirmed": sorted(self._confirmed),
            "missing_r": dict(self._missing_r),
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
        m._confirmed = set(int(i) for i in state.get("confirmed", ()))
        m._missing_r = {int(i): float(r) for i, r in state.get("missing_r", {}).items()}
        m._approach = {int(k): bool(v) for k, v in state["approach"].items()}
        m._last_event = None if state["last_event"] is None else tuple(state["last_event"])
        lr = state["last_result"]
        m._last_result = None if lr is None else EncounterResult(**lr)
        m.last_recall = [Recalled(**c) for c in state["last_recall"]]
        m.forgotten = int(state["forgotten"])
        return m


def _copy(s: Segment) -> Segment:
    return Segment.from_dict(s.to_dict())
