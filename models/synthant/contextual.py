r"""``synthant.contextual``: the DAC contextual layer and the Lévy search as a neurosim module.

A thin wrapper around the two engine-free cores, :class:`synthant.memory.ContextualMemory`
(STM, LTM, reliability, recall, memory answer; spec §1.5, §2) and
:class:`synthant.levy.LevySearch` (spec §3). Each tick (``step``) the module decodes the
position (``hda_global``) and the heading (``compass``), turns each new encounter of the
adaptive layer into one memory event, runs the missing-landmark check, starts and steps the
search, stores the run at feeder contact, and writes the target vectors that the mode
arbitration (not part of this module) chooses from.

Ports
-----
All sizes come from the parameters; defaults in brackets. Every port is a flat float64 array.
Vector codes are the ``home_vec`` code of ``pi.yaml``: a vector T of length D at angle φ_T
(PI frame, counter-clockwise from +x) is ``h_j = D cos(φ_T − φ_j)``, φ_j = 2πj/N, and
decodes with ``(2/N) Σ_j h_j (cos φ_j, sin φ_j)``; zero when off.

=====================  ===============  ====================================================
port                   size             encoding
=====================  ===============  ====================================================
``encounter_id`` (in)  channels [24]    1 on the hue channel (identity) of the current
                                        encounter (adaptive.yaml); a rising edge (> 0.5
                                        after ≤ 0.5) is one encounter event.
``landmark_size``      channels         pixels (2° each) of the landmark at its identity's
(in)                                    channel: range ρ = R / sin(size · pixel_deg / 2).
``bearing_map`` (in)   sectors x        the camera's pixels per 10° sector and hue channel
                       channels         around the encountered identities (adaptive.yaml;
                       [36 x 24]        flat index ``k * sectors + s`` for channel k,
                                        sector s), sector s centred at egocentric
                                        −180° + (s + ½)·360°/S (counter-clockwise, 0
                                        ahead); β of identity k = the circular centroid of
                                        channels k − 1 … k + 1, so that two landmarks met
                                        at once each get their own bearing.
``hda_local`` (in)     hda_cells [8]    local HDA accumulators (B, stored as is).
``hda_global`` (in)    hda_cells        global HDA accumulators: position by the normative
                                        decoding (2/N) Σ a_j u_j.
``compass`` (in)       hda_cells        ``(1 + cos(θ − φ_j)) / 2``: heading θ by the
                                        population vector.
``contact`` (in)       2                ``[nest, feeder]``; the rising edge of feeder stores
                                        the run (STM → LTM).
``odour_on`` (in)      1                chemo_on gate: > 0.5 disables the missing check (F2)
                                        and pre-empts the search.
``memory_target``      hda_cells        vector code of the memory-guided target T, relative to
                                        the position (MEMORY_GUIDED, §1.5).
``memory_on``          1                1 while a memory answer exists in this run.
``vector_target``      hda_cells        vector code of G_goal − position, G_goal the stored
                                        nest→feeder vector of the latest LTM sequence.
``vector_on``          1                1 when the LTM holds a sequence.
``search_target``      hda_cells        vector code of the Lévy search's target vector.
``search_on``          1                1 while the search is active.
``confidence``         1                the search's con while it is active, else the mean r
                                        of the identities seen so far (1 if none).
``answer``             angles x         memory answer density of eqs. 1-10 (sum 1) at the
                       distances        last recall, row-major ``[angle, distance]`` (index
                       [36 x 20]        ``a * distances + k``): γ_a = 360°·a/angles, ψ_k =
                                        k·distance_max·D/(distances − 1); 0 without one.
=====================  ===============  ====================================================

Recorded: ``mode`` (1,) every recorded tick, 0 nothing, 1 vector, 2 memory, 3 search (the
highest target on); ``position`` (2,), the decoded PI position. Per episode, at its end, one
column per landmark of ``landmarks`` (else per identity channel), NaN for never-seen
identities: ``reliability`` r; ``t_ret``, the last run the landmark was met; ``goal_vectors``
(2 per column), L → feeder = G_goal − P_L on the most recent sequence with L (the §4.1
readout). Trace attributes: ``landmark_ids`` (the column names), ``landmark_channels``,
``channel_hue_deg``, ``answer_angles_deg``, ``answer_distances``.

Events (payload keys in brackets):

* ``encounter`` (id, label, d, r_before, r_after, x, y = p_obs, stored, new);
* ``glimpse`` (id, label, range): an encounter edge without range and bearing, or out of
  range (``max_range``), not used;
* ``violation`` (id, label, cause = ``displaced`` | ``low_confidence``, d, r_before, r_after);
* ``missing`` (id, label, r_before, r_after, x, y = p_exp);
* ``search``: phase ``start`` (cause = the search kind, theta, con, landmark, x, y = m) and
  phase ``end`` (ended, con, duration in s);
* ``search_anchor`` (t since the search's start, x, y, cause);
* ``sequence`` (uid, segments, x, y = G_goal), at feeder contact.

Decisions (spec §10 asks for them to be explicit)
-------------------------------------------------
* **Encounter geometry waits for the bearing.** In adaptive.yaml ``bearing_map`` follows
  ``encounter_id`` by about 3 ticks. An edge is taken at once if its bearing and size are
  already there, else at the first tick they are (while the id stays on), at most
  ``geometry_wait`` ticks later. An edge whose geometry never arrives (the identity flickers
  on for a tick or two at the edge of the detection range) is only a ``glimpse`` event: with
  no range or bearing there is no perceived position, and a guess (r_det straight ahead) made
  12 of 14 such encounters false violations of unmoved landmarks in experiment (a). B
  (``hda_local``) and G (position) are snapshots at the edge, before the network's
  encounter-onset reset of ``hda_local``; p_obs uses the pose of the tick the geometry is read.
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
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
from pydantic import Field, NonNegativeFloat, NonNegativeInt, PositiveFloat, PositiveInt

from neurosim.plugin import MODULES, Module, ModuleContext, Params, Port

from .levy import LevyParams, LevySearch
from .memory import AnswerGrid, ContextualMemory, MemoryParams, mixture_density
from .popcode import centroid_angle, decode_angle, decode_vector, vector_code

_MODE_NONE, _MODE_VECTOR, _MODE_MEMORY, _MODE_SEARCH = 0.0, 1.0, 2.0, 3.0
_NOISE_BLOCK = 256  # route-noise draws per Generator call (a call costs as much as a draw)


class RouteNoiseParams(Params):
    r"""Route variability (spec §1.6): Ornstein-Uhlenbeck noise on the commanded heading.

    The memory and vector targets are rotated by an angle n(t) with
    ``n ← n·e^(−dt/τ) + σ·sqrt(1 − e^(−2 dt/τ))·ξ``, ξ ~ N(0, 1) (the exact discretisation of
    the OU process, stationary s.d. σ), so that each run visits a subset of the landmarks.

    Attributes
    ----------
    sigma_deg : float
        Stationary s.d. σ (deg), 10 (a mild meander).
    tau : float
        Correlation time τ (s), 3.
    training_sigma_deg : float
        σ in the first ``training_runs`` runs: 50 in experiment (a) (spec §10.2).
    training_runs : int
        Number of training runs with ``training_sigma_deg`` (0: none).
    """

    sigma_deg: NonNegativeFloat = 10.0
    tau: PositiveFloat = 3.0
    training_sigma_deg: NonNegativeFloat = 50.0
    training_runs: NonNegativeInt = 0


class ContextualParams(Params):
    """Parameters of ``synthant.contextual``.

    Attributes
    ----------
    memory : MemoryParams
        The contextual memory (spec §1.5, §2, §10 defaults).
    search : LevyParams
        The modified Lévy search (spec §3).
    channels, sectors, hda_cells : int
        Sizes of the identity, bearing and HDA/compass ports (24, 36, 8).
    landmark_radius : float
        Landmark radius R (m) of the range code ρ = R / sin(size · pixel_deg / 2).
    pixel_deg : float
        Camera pixel width (deg): 2.
    answer_angles, answer_distances : int
        Size of the ``answer`` grid (36 × 20).
    features : {"one_hot", "encounter_id"}
        Feature vector e of an encounter.
    target_origin : {"landmark", "robot"}
        Where the memory target's displacement is counted from (see the module notes).
    violation_search : {"missing", "low_confidence", "off"}
        Search started by a displaced landmark of r ≥ r_low.
    geometry_wait : int
        Ticks an encounter may wait for its bearing and size.
    max_range : float
        An encounter is a landmark within range (spec §1.4: ρ ≤ r_det): an edge whose range
        estimate is beyond ``max_range`` (0.45 m; true encounters are ≤ 0.38 m, 6 px) is a
        ``glimpse``. The adaptive layer's identity can flicker for a tick to a channel two
        away, whose size is then that of a far landmark of that hue.
    rearm_ticks, rearm_channels : int
        An encounter of identity k is an on-period of ``encounter_id`` channel k after at least
        ``rearm_ticks`` (10) ticks with channels k − c … k + c off, c = ``rearm_channels`` (2).
        The identity flickers during a pass, to the next channel and to one two away (in
        arena A, 30° apart, that is the neighbouring landmark's: with c = 1, 22 % of the
        encounters were such false identities, against 5 % with one encounter per on-period
        of any channel), and one pass must be one reliability update (spec §2.6); a landmark
        more than c channels from one still in range is its own encounter (with a single
        on-period for all channels, a landmark met while another was in range was lost: in
        arena A some were never met in 20 runs).
    landmarks : dict of str to float, optional
        Landmark name → hue (deg), as in the arena (its ``landmark_hue_deg`` attr). Each name
        labels the identity channel nearest its hue, and the per-episode datasets get one
        column per landmark (attr ``landmark_ids`` = the names). Default: one column per
        channel, labelled ``hue_000``, ``hue_015``, ...
    route_noise : RouteNoiseParams
        Ornstein-Uhlenbeck heading noise on the memory and vector targets (spec §1.6).
    search_steer_length : float
        Length (m) the search target is written with (its direction is the search's). The
        circuit turns by 2 D sin e for a target of length D, so 0.5 m gives the §1.2 primitive
        ω = ω_max sin e for every flight. With the true remaining flight length (median
        0.1 m, eq. 11) the robot hardly turned and a "search" drove nearly straight on.
    """

    memory: MemoryParams = Field(default_factory=MemoryParams)
    search: LevyParams = Field(default_factory=LevyParams)
    channels: PositiveInt = 24
    sectors: PositiveInt = 36
    hda_cells: int = Field(8, ge=3)
    landmark_radius: PositiveFloat = 0.04
    pixel_deg: PositiveFloat = 2.0
    answer_angles: PositiveInt = 36
    answer_distances: int = Field(20, ge=2)
    features: Literal["one_hot", "encounter_id"] = "one_hot"
    target_origin: Literal["landmark", "robot"] = "landmark"
    violation_search: Literal["missing", "low_confidence", "off"] = "missing"
    geometry_wait: int = Field(6, ge=0)
    max_range: PositiveFloat = 0.45
    rearm_ticks: int = Field(10, ge=1)
    rearm_channels: NonNegativeInt = 2
    landmarks: dict[str, float] | None = None
    route_noise: RouteNoiseParams = Field(default_factory=RouteNoiseParams)
    search_steer_length: PositiveFloat = 0.5


def landmark_range(size: float, radius: float, pixel_deg: float = 2.0) -> float | None:
    """Range ρ = R / sin(size · pixel_deg / 2) from a pixel count, None for no pixels."""
    if not size > 0:
        return None
    half = math.radians(min(180.0, size * pixel_deg) / 2.0)
    return radius / math.sin(half)


@MODULES.register("synthant.contextual")
class Contextual(Module):
    """The contextual layer and the Lévy search (see the module docstring for the ports).

    Parameters
    ----------
    params : ContextualParams
        Validated parameters.
    ctx : ModuleContext
        ``dt``, ``rng`` (the search's stream), tick/episode and events.
    """

    Params = ContextualParams

    def __init__(self, params: ContextualParams, ctx: ModuleContext):
        super().__init__(params, ctx)
        p = params
        nc, ns, nh = p.channels, p.sectors, p.hda_cells
        self.inputs = {
            "encounter_id": Port(nc, "1 on the identity of the current encounter"),
            "landmark_size": Port(nc, "landmark size in pixels at its identity"),
            "bearing_map": Port(ns * nc, "pixels per sector and hue channel"),
            "hda_local": Port(nh, "local HDA accumulators"),
            "hda_global": Port(nh, "global HDA accumulators"),
            "compass": Port(nh, "(1 + cos(theta - phi_j)) / 2"),
            "contact": Port(2, "[nest, feeder] contact"),
            "odour_on": Port(1, "chemo_on gate"),
        }
        self.outputs = {
            "memory_target": Port(nh, "memory target T, D cos(phi_T - phi_j)"),
            "memory_on": Port(1, "1 while a memory answer exists"),
            "vector_target": Port(nh, "G_goal - position, D cos(phi - phi_j)"),
            "vector_on": Port(1, "1 when a nest-feeder vector is stored"),
            "search_target": Port(nh, "Levy search target, D cos(phi - phi_j)"),
            "search_on": Port(1, "1 while the search is active"),
            "confidence": Port(1, "search con, else mean r"),
            "answer": Port(p.answer_angles * p.answer_distances,
                           "memory answer density [angle, distance]"),
        }
        # channel labels (events), and the channels recorded per episode with their names
        self.labels = [f"hue_{round(360.0 * k / nc):03d}" for k in range(nc)]
        self.columns = list(range(nc))
        if p.landmarks is not None:
            self.columns = [round(h / 360.0 * nc) % nc for h in p.landmarks.values()]
            if len(set(self.columns)) != len(self.columns):
                raise ValueError(f"landmarks: two hues share an identity channel (channels "
                                 f"{self.columns} for {list(p.landmarks)})")
            for name, k in zip(p.landmarks, self.columns, strict=True):
                self.labels[k] = name
        self.column_ids = [self.labels[k] for k in self.columns]
        m = p.memory
        self.grid = AnswerGrid(2.0 * np.pi * np.arange(p.answer_angles) / p.answer_angles,
                               np.linspace(0.0, m.distance_max * m.diagonal, p.answer_distances))
        self.memory = ContextualMemory(m)
        self.search = LevySearch(p.search, ctx.rng)
        # route noise has its own stream (the search's draws stay as they were)
        self._noise_rng = ctx.stream("noise")
        self._noise = np.zeros(_NOISE_BLOCK)
        self._noise_i = _NOISE_BLOCK
        self._heading_noise = 0.0
        self._sigma = 0.0
        self.mode = np.zeros(1)
        self.position = np.zeros(2)
        self._reset_run()

    # ------------------------------------------------------------------ helpers

    def _reset_run(self) -> None:
        """Per-run state: edges, pending encounters, targets."""
        nc = self.params.channels
        # ticks since each encounter_id channel was last on
        self._off = np.full(nc, self.params.rearm_ticks, dtype=np.int64)
        self._prev_feeder = False
        self._stored = False  # this run's sequence is in the LTM
        self._last = (np.zeros(self.params.hda_cells), np.zeros(2), 0)  # hda_local, pos, tick
        # identity -> (ticks waited, B snapshot, G snapshot)
        self._pending: dict[int, tuple[int, np.ndarray, np.ndarray]] = {}
        self._target: np.ndarray | None = None  # V* of the last recall
        self._origin = np.zeros(2)  # where T's displacement counts from
        self._answer = np.zeros(self.params.answer_angles * self.params.answer_distances)
        self._search_cmd_target = np.zeros(2)
        self._anchors_emitted = 0
        self._search_t0 = 0

    def _features(self, k: int, enc: np.ndarray) -> np.ndarray:
        if self.params.features == "one_hot":
            e = np.zeros(self.params.channels)
            e[k] = 1.0
            return e
        return np.clip(enc, 0.0, 1.0)

    def _mean_r(self) -> float:
        r = self.memory.r
        return float(np.mean(list(r.values()))) if r else 1.0

    def _row(self, table: dict[int, Any], shape: tuple[int, ...] = ()) -> np.ndarray:
        """One value of ``table`` (identity → value) per recorded column, NaN where absent."""
        out = np.full((len(self.columns), *shape), np.nan)
        for j, k in enumerate(self.columns):
            if k in table:
                out[j] = table[k]
        return out

    def reliability_row(self) -> np.ndarray:
        """Return r per recorded column (NaN for never-seen identities)."""
        return self._row(self.memory.r)

    # ------------------------------------------------------------------ Module interface

    def init(self, outputs: dict[str, np.ndarray]) -> None:
        """Write the (empty) outputs."""
        self._write(outputs)

    def on_episode_start(self, index: int) -> None:
        """Start run ``index + 1``: clear the STM and the per-run state, re-allow F5."""
        self.memory.start_run(index + 1)
        self.search.new_run()
        self._reset_run()
        rn = self.params.route_noise
        self._sigma = math.radians(rn.training_sigma_deg if index < rn.training_runs
                                   else rn.sigma_deg)
        self._heading_noise = 0.0

    def on_episode_end(self, index: int, outcome: str) -> dict[str, np.ndarray]:
        """Stop any search; return r per identity channel, goal vectors and return times.

        A goal run is stored by :meth:`step` at the feeder-contact edge: the arena's goal
        ends the episode after a closing tick, in which ``contact`` reaches this module.
        """
        if self.search.active:
            self.search.stop()
            self._emit_search_end("episode_end")
        return {"reliability": self.reliability_row(),
                "goal_vectors": self._row(self.memory.goal_vectors(), (2,)),
                "t_ret": self._row(self.memory.t_ret)}

    def _store_run(self, hda_local, pos, tick) -> None:
        """STM -> LTM at the feeder (once per run)."""
        if self._stored:
            return
        self._stored = True
        seq = self.memory.on_goal(hda_local, pos, tick)
        self.ctx.emit("sequence", uid=seq.uid, segments=len(seq.segments),
                      x=float(pos[0]), y=float(pos[1]))
        self._target = None
        self._answer[:] = 0.0

    def episode_recordables(self) -> dict[str, tuple[int, ...]]:
        """Per episode: ``reliability``, ``t_ret`` (columns,) and ``goal_vectors`` (columns, 2)."""
        nc = len(self.columns)
        return {"reliability": (nc,), "goal_vectors": (nc, 2), "t_ret": (nc,)}

    def recordables(self) -> dict[str, np.ndarray]:
        """``mode`` (0 none, 1 vector, 2 memory, 3 search) and the decoded ``position``."""
        return {"mode": self.mode, "position": self.position}

    def trace_attrs(self) -> dict[str, Any]:
        """Channel labels and hues, and the axes of the ``answer`` grid."""
        nc = self.params.channels
        return {
            "landmark_ids": list(self.column_ids),
            "landmark_channels": list(self.columns),
            "channel_hue_deg": [360.0 * k / nc for k in range(nc)],
            "answer_angles_deg": np.rad2deg(self.grid.gamma).tolist(),
            "answer_distances": self.grid.psi.tolist(),
        }

    def dataset_attrs(self) -> dict[str, dict[str, Any]]:
        """Name the columns of the per-episode ``reliability`` dataset (normative attr)."""
        ids = {"landmark_ids": list(self.column_ids)}
        return {"reliability": ids, "goal_vectors": ids, "t_ret": ids}

    def step(self, inputs: dict[str, np.ndarray], outputs: dict[str, np.ndarray]) -> None:
        """Handle one tick: encounters, missing check, search, feeder contact; write outputs."""
        p = self.params
        tick = int(self.ctx.tick)
        pos = decode_vector(np.ravel(inputs["hda_global"]))
        heading = decode_angle(np.ravel(inputs["compass"]))
        self.position[:] = pos
        enc = np.ravel(inputs["encounter_id"]).astype(float)
        on = enc > 0.5
        odour = bool(np.ravel(inputs["odour_on"])[0] > 0.5)
        hda_local = np.ravel(inputs["hda_local"]).astype(float)

        rising = np.flatnonzero(on & (self._off > 0))
        if rising.size:
            # a channel whose neighbourhood k-c..k+c was quiet starts an encounter; of two
            # near channels starting on one tick (one landmark) the stronger one is it
            c, n = p.rearm_channels, on.size
            around = np.arange(-c, c + 1)
            taken: list[int] = []
            for k in sorted(rising.tolist(), key=lambda k: -enc[k]):
                if (self._off[(k + around) % n].min() >= p.rearm_ticks
                        and all(min((k - t) % n, (t - k) % n) > c for t in taken)):
                    taken.append(k)
                    self._pending[k] = (0, hda_local.copy(), pos.copy())
        self._off[on] = 0
        self._off[~on] += 1
        self._last = (hda_local, pos, tick)  # both are fresh arrays this tick

        started_now = False
        rs: list[float] = []
        ids: list[int] = []
        size = np.ravel(inputs["landmark_size"])
        bmap = np.reshape(inputs["bearing_map"], (p.channels, p.sectors))
        for k in sorted(self._pending):
            waited, b_snap, g_snap = self._pending[k]
            beta = centroid_angle(bmap.take([k - 1, k, k + 1], axis=0, mode="wrap").sum(0))
            rho = landmark_range(float(size[k]), p.landmark_radius, p.pixel_deg)
            complete = rho is not None and beta is not None
            if not complete and on[k] and waited < p.geometry_wait:
                self._pending[k] = (waited + 1, b_snap, g_snap)
                continue
            del self._pending[k]
            if not complete or rho > p.max_range:
                self.ctx.emit("glimpse", id=k, label=self.labels[k],
                              range=None if rho is None else float(rho))
                continue
            res, p_obs = self._encounter(k, enc, rho, beta, pos, heading, b_snap, g_snap, tick)
            rs.append(res.r_after)
            ids.append(k)
            started_now |= self._maybe_search(k, res, pos)

        if not odour:
            for miss in self.memory.check_missing(pos, tick, perceived=np.flatnonzero(on)):
                self.ctx.emit("missing", id=miss.identity, label=self.labels[miss.identity],
                              r_before=miss.r_before, r_after=miss.r_after,
                              x=float(miss.expected[0]), y=float(miss.expected[1]))
                searching = self.search.active
                if self._start_search(miss.identity, "missing", miss.r_after, pos):
                    started_now = True
                elif searching:  # a violation during a search only updates con (§3.1)
                    rs.append(miss.r_after)
                    ids.append(miss.identity)

        self._search_cmd_target = np.zeros(2)
        if self.search.active:
            cmd = self.search.step(pos, None if started_now else rs, odour, self.ctx.dt,
                                   ids=None if started_now else ids)
            self._emit_anchors()
            if cmd.ended is not None:
                self._emit_search_end(cmd.ended)
            else:
                t = np.asarray(cmd.target, dtype=float)
                n = math.hypot(t[0], t[1])
                self._search_cmd_target = t * (p.search_steer_length / n) if n > 0 else t

        feeder = bool(np.ravel(inputs["contact"])[1] > 0.5)
        if feeder and not self._prev_feeder:
            self._store_run(hda_local, pos, tick)
        self._prev_feeder = feeder
        if self._sigma > 0.0:
            self._step_noise()
        self._write(outputs)

    def _step_noise(self) -> None:
        """One exact OU step of the heading noise n (see :class:`RouteNoiseParams`)."""
        if self._noise_i == _NOISE_BLOCK:
            self._noise = self._noise_rng.standard_normal(_NOISE_BLOCK)
            self._noise_i = 0
        a = math.exp(-self.ctx.dt / self.params.route_noise.tau)
        self._heading_noise = (self._heading_noise * a
                               + self._sigma * math.sqrt(1.0 - a * a) * self._noise[self._noise_i])
        self._noise_i += 1

    # ------------------------------------------------------------------ events

    def _encounter(self, k, enc, rho, beta, pos, heading, b_snap, g_snap, tick):
        """One encounter event: p_obs, eq. 12, STM, recall and the memory answer."""
        p = self.params
        ang = heading + beta
        p_obs = pos + rho * np.array([math.cos(ang), math.sin(ang)])
        e = self._features(k, enc)
        res = self.memory.on_encounter(k, e, p_obs, b_snap, g_snap, tick)
        self.ctx.emit("encounter", id=k, label=self.labels[k], d=res.d, r_before=res.r_before,
                      r_after=res.r_after, x=float(p_obs[0]), y=float(p_obs[1]),
                      stored=res.stored, new=res.new_identity)
        if res.violation or res.low_confidence:
            self.ctx.emit("violation", id=k, label=self.labels[k],
                          cause="low_confidence" if res.low_confidence else "displaced",
                          d=res.d, r_before=res.r_before, r_after=res.r_after)
        rec = self.memory.recall(e, tick)
        if rec:
            ans = self.memory.memory_answer(rec)
            if ans.mode is not None:
                g, psi = ans.mode
                self._target = psi * np.array([math.cos(g), math.sin(g)])
                self._origin = p_obs.copy() if p.target_origin == "landmark" else pos.copy()
                self._answer[:] = mixture_density(ans.components, self.grid).ravel()
        return res, p_obs

    def _maybe_search(self, k: int, res, pos) -> bool:
        if res.low_confidence:
            return self._start_search(k, "low_confidence", res.r_after, pos)
        if res.violation and self.params.violation_search != "off":
            return self._start_search(k, self.params.violation_search, res.r_after, pos)
        return False

    def _start_search(self, k: int, kind: str, r: float, pos) -> bool:
        if not self.search.start(pos, kind, r, landmark=k):
            return False
        self._anchors_emitted = 0
        self._search_t0 = int(self.ctx.tick)
        self.ctx.emit("search", phase="start", cause=kind, theta=self.search.theta,
                      con=self.search.con, landmark=k, x=float(pos[0]), y=float(pos[1]))
        self._emit_anchors()
        return True

    def _emit_anchors(self) -> None:
        anchors = self.search.anchors
        for a in anchors[self._anchors_emitted:]:
            self.ctx.emit("search_anchor", t=a.t, x=a.x, y=a.y, cause=a.cause)
        self._anchors_emitted = len(anchors)

    def _emit_search_end(self, reason: str) -> None:
        self.ctx.emit("search", phase="end", ended=reason, con=self.search.con,
                      duration=(int(self.ctx.tick) - self._search_t0) * self.ctx.dt)

    # ------------------------------------------------------------------ outputs

    def _write(self, outputs: dict[str, np.ndarray]) -> None:
        nh = self.params.hda_cells
        pos = self.position
        zero = np.zeros(nh)
        mem_on = self._target is not None
        mem = (self._target - (pos - self._origin)) if mem_on else None
        g_goal = self.memory.feeder_vector()
        search_on = self.search.active
        vec = g_goal - pos if g_goal is not None else None
        if self._heading_noise != 0.0:  # route noise turns the commanded headings (§1.6)
            c, s_ = math.cos(self._heading_noise), math.sin(self._heading_noise)
            rot = np.array([[c, -s_], [s_, c]])
            mem = rot @ mem if mem_on else mem
            vec = rot @ vec if vec is not None else vec
        vals = {
            "memory_target": vector_code(mem, nh) if mem_on else zero,
            "memory_on": float(mem_on),
            "vector_target": vector_code(vec, nh) if vec is not None else zero,
            "vector_on": float(g_goal is not None),
            "search_target": vector_code(self._search_cmd_target, nh) if search_on else zero,
            "search_on": float(search_on),
            "confidence": self.search.con if search_on else self._mean_r(),
            "answer": self._answer,
        }
        for name, v in vals.items():
            arr = outputs.get(name)
            if arr is not None:
                arr[...] = np.reshape(v, arr.shape) if np.ndim(v) else v
        self.mode[0] = (_MODE_SEARCH if search_on else _MODE_MEMORY if mem_on
                        else _MODE_VECTOR if g_goal is not None else _MODE_NONE)

    # ------------------------------------------------------------------ checkpoints

    def get_state(self) -> dict[str, Any]:
        """Plain snapshot: the cores' ``state()`` (with the search's random stream) and ours."""
        own = {
            "off": self._off.copy(), "prev_feeder": self._prev_feeder, "stored": self._stored,
            "last": (self._last[0].copy(), self._last[1].copy(), self._last[2]),
            "pending": {k: (w, b.copy(), g.copy()) for k, (w, b, g) in self._pending.items()},
            "target": None if self._target is None else self._target.copy(),
            "origin": self._origin.copy(), "answer": self._answer.copy(),
            "search_target": self._search_cmd_target.copy(),
            "anchors_emitted": self._anchors_emitted, "search_t0": self._search_t0,
            "mode": self.mode.copy(), "position": self.position.copy(),
            "noise_rng": self._noise_rng.bit_generator.state, "noise": self._noise.copy(),
            "noise_i": self._noise_i, "heading_noise": self._heading_noise,
            "sigma": self._sigma,
        }
        return {"memory": self.memory.state(), "search": self.search.state(), "own": own}

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`get_state` snapshot (the search keeps ``ctx.rng``, takes its state)."""
        # this build's parameters, not the checkpoint's: a restore may branch into new ones
        self.memory = ContextualMemory.from_state(state["memory"], self.params.memory)
        self.search.load_state(state["search"])
        o = state["own"]
        self._off = np.array(o["off"], dtype=np.int64)
        self._prev_feeder = bool(o["prev_feeder"])
        self._stored = bool(o["stored"])
        self._last = (np.array(o["last"][0]), np.array(o["last"][1]), int(o["last"][2]))
        self._pending = {int(k): (int(w), np.array(b), np.array(g))
                         for k, (w, b, g) in o["pending"].items()}
        self._target = None if o["target"] is None else np.array(o["target"])
        self._origin = np.array(o["origin"])
        self._answer = np.array(o["answer"])
        self._search_cmd_target = np.array(o["search_target"])
        self._anchors_emitted = int(o["anchors_emitted"])
        self._search_t0 = int(o["search_t0"])
        self.mode[:] = o["mode"]
        self.position[:] = o["position"]
        self._noise_rng.bit_generator.state = o["noise_rng"]
        self._noise = np.array(o["noise"])
        self._noise_i = int(o["noise_i"])
        self._heading_noise = float(o["heading_noise"])
        self._sigma = float(o["sigma"])
