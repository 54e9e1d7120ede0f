"""The ``synthant.contextual`` module class (ports, events and decisions: the package notes)."""

from __future__ import annotations

import math
from functools import cached_property
from typing import Any, Literal

import numpy as np

from neurosim.plugin import MODULES, ConfigError, ExportHints, Module, ModuleContext, Port, Trace

from ..arena import Arena, ArenaFacts
from ..export import contextual_hints
from ..levy import LevySearch
from ..memory import AnswerGrid, ContextualMemory, EncounterResult, MemoryParams, mixture_density
from ..popcode import decode_angle, decode_vector, directions
from .encounter import Encounter, encounter_at
from .params import ARENA_FACTS, ContextualParams

#: ``behaviour`` cells (contextual.yaml) in order, and the ``mode`` code recorded for each
BEHAVIOURS = ("avoid", "feeder_approach", "search", "memory", "vector", "explore")
MODE_CODES = (5.0, 4.0, 3.0, 2.0, 1.0, 0.0)


@MODULES.register("synthant.contextual")
class Contextual(Module):
    """The contextual layer and the Lévy search (see the package notes for the ports).

    Parameters
    ----------
    params : ContextualParams
        Validated parameters.
    ctx : ModuleContext
        ``dt``, ``rng`` (the search's stream), tick/episode, events, and ``peers`` (the arena).
    """

    Params = ContextualParams
    params: ContextualParams
    memory: ContextualMemory

    def __init__(self, params: ContextualParams, ctx: ModuleContext):
        super().__init__(params, ctx)
        p = params
        nc, ns, nh = p.channels, p.sectors, p.hda_cells
        self.inputs = {
            "encounter_id": Port(nc, "1 on the identity channel of each current encounter"),
            "encounter_size": Port(nc, "apparent size (pixels) at onset, per channel"),
            "encounter_bearing": Port(ns * nc, "sector profile at onset, per channel"),
            "hda_local": Port(nh, "local HDA accumulators"),
            "hda_global": Port(nh, "global HDA accumulators"),
            "contact": Port(2, "[nest, feeder] contact"),
            "odour_on": Port(1, "chemo_on gate"),
            "behaviour": Port(len(BEHAVIOURS), "one-hot winning gate of the arbitration"),
            "onset_compass": Port(nh, "compass of the image behind this tick's edges"),
            "onset_hda_global": Port(nh, "global HDA of the image behind this tick's edges"),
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
        self.search = LevySearch(p.search, ctx.rng)
        self.mode = np.zeros(1)
        self.position = np.zeros(2)
        self._vec = np.zeros(2)  # the target vector whose code is being written
        self._ring = directions(nh)  # u_j, bound once: three codes per tick are made with it
        self._reset_run()

    # ------------------------------------------------------------------ the arena's facts

    @cached_property
    def facts(self) -> ArenaFacts:
        """The geometry the system's ``synthant.arena`` publishes (read once, via peers)."""
        arenas = [m for m in self.ctx.peers.values() if isinstance(m, Arena)]
        if len(arenas) != 1:
            raise ConfigError(f"synthant.contextual needs exactly one synthant.arena module in "
                              f"the system (found {len(arenas)}): it reads the arena's "
                              "geometry (landmark radius, pixel width, r_det, diagonal)")
        return arenas[0].geometry()

    @cached_property
    def memory_params(self) -> MemoryParams:
        """``params.memory`` with the arena's diagonal, r_det and hysteresis."""
        f = self.facts
        return self.params.memory.model_copy(update={k: getattr(f, k) for k in ARENA_FACTS})

    @cached_property
    def grid(self) -> AnswerGrid:
        """The ``answer`` port's (angle × distance) grid over [0, distance_max·D]."""
        p, m = self.params, self.memory_params
        return AnswerGrid(2.0 * np.pi * np.arange(p.answer_angles) / p.answer_angles,
                          np.linspace(0.0, m.distance_max * m.diagonal, p.answer_distances))

    # ------------------------------------------------------------------ helpers

    def _reset_run(self) -> None:
        """Per-run state: edges and targets (2-vectors as float pairs: no array per tick)."""
        self._was_on: list[int] = []  # the encounter_id channels on at the last tick
        self._prev_feeder = False
        self._stored = False  # this run's sequence is in the LTM
        self._target: tuple[float, float] | None = None  # V* of the last recall
        self._origin = (0.0, 0.0)  # where T's displacement counts from
        self._answer = np.zeros(self.params.answer_angles * self.params.answer_distances)
        self._search_cmd_target = (0.0, 0.0)
        self._anchors_emitted = 0
        self._search_t0 = 0

    def _features(self, k: int, enc: np.ndarray) -> np.ndarray:
        if self.params.features == "one_hot":
            e = np.zeros(self.params.channels)
            e[k] = 1.0
            return e
        return np.clip(enc, 0.0, 1.0)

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
        """Build the memory on the arena's geometry; write the (empty) outputs."""
        self.memory = ContextualMemory(self.memory_params)
        self._write(outputs)

    def on_episode_start(self, index: int) -> None:
        """Start run ``index + 1``: clear the STM and the per-run state, re-allow F5."""
        self.memory.start_run(index + 1)
        self.search.new_run()
        self._reset_run()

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

    def _store_run(self, hda_local: np.ndarray, pos: np.ndarray, tick: int) -> None:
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
        """``mode``, the circuit's winning gate (:data:`MODE_CODES`), and ``position``."""
        return {"mode": self.mode, "position": self.position}

    def trace_attrs(self) -> dict[str, Any]:
        """Channel labels and hues, the answer grid's axes, mode labels, the arena facts used."""
        nc = self.params.channels
        m = self.memory_params
        return {
            "landmark_ids": list(self.column_ids),
            "landmark_channels": list(self.columns),
            "channel_hue_deg": [360.0 * k / nc for k in range(nc)],
            "answer_angles_deg": np.rad2deg(self.grid.gamma).tolist(),
            "answer_distances": self.grid.psi.tolist(),
            "mode_labels": [BEHAVIOURS[MODE_CODES.index(float(c))]
                            for c in range(len(BEHAVIOURS))],
            # the arena's geometry as the memory used it, so an analysis of the trace needs no
            # second copy of it (the readout's grid scales with the diagonal)
            **{f"memory_{k}": float(getattr(m, k)) for k in ARENA_FACTS},
        }

    def dataset_attrs(self) -> dict[str, dict[str, Any]]:
        """Name the columns of the per-episode ``reliability`` dataset (normative attr)."""
        ids = {"landmark_ids": list(self.column_ids)}
        return {"reliability": ids, "goal_vectors": ids, "t_ret": ids}

    @classmethod
    def export_hints(cls, trace: Trace, name: str) -> ExportHints:
        """Count searches, encounters, violations per run; give units (:mod:`synthant.export`)."""
        return contextual_hints(trace, name)

    def step(self, inputs: dict[str, np.ndarray], outputs: dict[str, np.ndarray]) -> None:
        """Handle one tick: encounters, missing check, search, feeder contact; write outputs.

        The ports are flat float64 arrays; what is read of them every tick is read as Python
        numbers, so a tick without an event makes no array (the 8-cell codes go through
        :mod:`synthant.popcode` into preallocated buffers).
        """
        p = self.params
        tick = int(self.ctx.tick)
        pos = decode_vector(inputs["hda_global"], out=self.position)
        for j, b in enumerate(inputs["behaviour"].tolist()):
            if b > 0.5:
                self.mode[0] = MODE_CODES[j]
                break
        else:
            self.mode[0] = MODE_CODES[-1]
        enc = inputs["encounter_id"]
        on = [k for k, v in enumerate(enc.tolist()) if v > 0.5]
        rising = [k for k in on if k not in self._was_on]
        self._was_on = on
        odour = inputs["odour_on"][0] > 0.5
        # no copies: the memory copies what it keeps (on_encounter, on_goal)
        hda_local = inputs["hda_local"]

        started_now = False
        rs: list[float] = []
        ids: list[int] = []
        if rising:
            size = inputs["encounter_size"]
            bearing = np.reshape(inputs["encounter_bearing"], (p.channels, p.sectors))
            seen_from = decode_vector(inputs["onset_hda_global"])
            seen_heading = decode_angle(inputs["onset_compass"])
            for k in rising:
                e = encounter_at(k, size, bearing, seen_from, seen_heading, self.facts)
                res = self._encounter(e, enc, pos, hda_local, tick)
                rs.append(res.r_after)
                ids.append(k)
                started_now |= self._maybe_search(k, res, pos, e.p_obs)

        for miss in self.memory.check_missing(pos, tick, perceived=on, odour=bool(odour)):
            p_exp = np.asarray(miss.expected, dtype=float)
            self.ctx.emit("missing", id=miss.identity, label=self.labels[miss.identity],
                          r_before=miss.r_before, r_after=miss.r_after,
                          x=float(p_exp[0]), y=float(p_exp[1]))
            searching = self.search.active
            # in the odour the feeder approach has the robot: no search starts (§3.1)
            if not odour and self._start_search(miss.identity, "missing", miss.r_after, pos):
                started_now = True
            elif searching:  # a violation during a search only updates con (§3.1)
                rs.append(miss.r_after)
                ids.append(miss.identity)

        self._search_cmd_target = (0.0, 0.0)
        if self.search.active:
            cmd = self.search.step(pos, None if started_now else rs, bool(odour), self.ctx.dt,
                                   ids=None if started_now else ids)
            self._emit_anchors()
            if cmd.ended is not None:
                self._emit_search_end(cmd.ended)
            else:
                tx, ty = cmd.target.tolist()
                n = math.hypot(tx, ty)
                if n > 0:
                    s = p.search_steer_length / n
                    tx, ty = tx * s, ty * s
                self._search_cmd_target = (tx, ty)

        feeder = inputs["contact"][1] > 0.5
        if feeder and not self._prev_feeder:
            self._store_run(hda_local, pos, tick)
        self._prev_feeder = bool(feeder)
        self._write(outputs)

    # ------------------------------------------------------------------ events

    def _encounter(self, e: Encounter, enc: np.ndarray, pos: np.ndarray, hda_local: np.ndarray,
                   tick: int) -> EncounterResult:
        """One encounter event: eq. 12, STM, recall and the memory answer.

        B (``hda_local``) and G (``pos``) are this tick's: hda_local empties on the next one
        (pi.yaml).
        """
        k, p_obs = e.channel, e.p_obs
        feat = self._features(k, enc)
        res = self.memory.on_encounter(k, feat, p_obs, hda_local, pos, tick)
        self.ctx.emit("encounter", id=k, label=self.labels[k], d=res.d, r_before=res.r_before,
                      r_after=res.r_after, x=float(p_obs[0]), y=float(p_obs[1]),
                      range=e.range, bearing=e.bearing, stored=res.stored,
                      new=res.new_identity, retracted=res.retracted)
        if res.violation or res.low_confidence:
            self.ctx.emit("violation", id=k, label=self.labels[k],
                          cause="low_confidence" if res.low_confidence else "displaced",
                          d=res.d, r_before=res.r_before, r_after=res.r_after)
        rec = self.memory.recall(feat, tick)
        if rec:
            ans = self.memory.memory_answer(rec)
            if ans.mode is not None:
                g, psi = ans.mode
                self._target = (float(psi * math.cos(g)), float(psi * math.sin(g)))
                origin = p_obs if self.params.target_origin == "landmark" else pos
                self._origin = (float(origin[0]), float(origin[1]))
                self._answer[:] = mixture_density(ans.components, self.grid).ravel()
        return res

    def _maybe_search(self, k: int, res: EncounterResult, pos: np.ndarray,
                      p_obs: np.ndarray) -> bool:
        if res.low_confidence:
            at = p_obs if self.params.lc_origin == "landmark" else pos
            return self._start_search(k, "low_confidence", res.r_after, at)
        kind = self.params.violation_search
        if res.violation and kind != "off":
            return self._start_search(k, kind, res.r_after, pos)
        return False

    def _start_search(self, k: int, kind: Literal["missing", "low_confidence"], r: float,
                      pos: np.ndarray) -> bool:
        if not self.search.start(pos, kind, r, landmark=k):
            return False
        self._anchors_emitted = 0
        self._search_t0 = int(self.ctx.tick)
        self.ctx.emit("search", phase="start", cause=kind, theta=self.search.theta,
                      con=self.search.con, landmark=k, x=float(pos[0]), y=float(pos[1]))
        self._emit_anchors()
        return True

    def _emit_anchors(self) -> None:
        new = self.search.anchors_from(self._anchors_emitted)
        for a in new:
            self.ctx.emit("search_anchor", t=a.t, x=a.x, y=a.y, cause=a.cause)
        self._anchors_emitted += len(new)

    def _emit_search_end(self, reason: str) -> None:
        self.ctx.emit("search", phase="end", ended=reason, con=self.search.con,
                      duration=(int(self.ctx.tick) - self._search_t0) * self.ctx.dt)

    # ------------------------------------------------------------------ outputs

    def _write(self, outputs: dict[str, np.ndarray]) -> None:
        """Write the ports in place (every tick: no code array or table is built for it)."""
        target = self._target
        g_goal = self.memory.feeder_xy()
        search_on = self.search.active
        px, py = self.position.tolist()
        if target is None:
            self._code(outputs, "memory_target", None)
        else:  # T = V* - (position - origin)
            ox, oy = self._origin
            self._code(outputs, "memory_target", (target[0] - (px - ox), target[1] - (py - oy)))
        self._code(outputs, "vector_target",
                   (g_goal[0] - px, g_goal[1] - py) if g_goal is not None else None)
        self._code(outputs, "search_target", self._search_cmd_target if search_on else None)
        for name, v in (("memory_on", float(target is not None)),
                        ("vector_on", float(g_goal is not None)),
                        ("search_on", float(search_on)),
                        ("confidence", self.search.con if search_on else self.memory.mean_r())):
            arr = outputs.get(name)
            if arr is not None:
                arr[0] = v
        arr = outputs.get("answer")
        if arr is not None:
            np.copyto(arr, self._answer)

    def _code(self, outputs: dict[str, np.ndarray], name: str,
              v: tuple[float, float] | None) -> None:
        """Write the vector code of ``v`` (zeros for None) into port ``name``, if bound."""
        arr = outputs.get(name)
        if arr is None:
            return
        if v is None:
            arr.fill(0.0)
        else:
            self._vec[0], self._vec[1] = v
            self._ring.dot(self._vec, out=arr)  # popcode.vector_code's h_j = u_j · v

    # ------------------------------------------------------------------ checkpoints

    def _on_mask(self) -> np.ndarray:
        """Return the channels on at the last tick as the (channels,) mask snapshots hold."""
        mask = np.zeros(self.params.channels, dtype=np.bool_)
        mask[self._was_on] = True
        return mask

    def get_state(self) -> dict[str, Any]:
        """Plain snapshot: the cores' ``state()`` (with the search's random stream) and ours."""
        own = {
            "was_on": self._on_mask(), "prev_feeder": self._prev_feeder,
            "stored": self._stored,
            "target": None if self._target is None else np.array(self._target),
            "origin": np.array(self._origin), "answer": self._answer.copy(),
            "search_target": np.array(self._search_cmd_target),
            "anchors_emitted": self._anchors_emitted, "search_t0": self._search_t0,
            "mode": self.mode.copy(), "position": self.position.copy(),
        }
        return {"memory": self.memory.state(), "search": self.search.state(), "own": own}

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`get_state` snapshot (the search keeps ``ctx.rng``, takes its state)."""
        # this build's parameters, not the checkpoint's: a restore may branch into new ones
        self.memory = ContextualMemory.from_state(state["memory"], self.memory_params)
        self.search.load_state(state["search"])
        o = state["own"]
        self._was_on = np.flatnonzero(np.asarray(o["was_on"], dtype=bool)).tolist()
        self._prev_feeder = bool(o["prev_feeder"])
        self._stored = bool(o["stored"])
        self._target = None if o["target"] is None else _pair(o["target"])
        self._origin = _pair(o["origin"])
        self._answer = np.array(o["answer"])
        self._search_cmd_target = _pair(o["search_target"])
        self._anchors_emitted = int(o["anchors_emitted"])
        self._search_t0 = int(o["search_t0"])
        self.mode[:] = o["mode"]
        self.position[:] = o["position"]


def _pair(v: Any) -> tuple[float, float]:
    """Return a snapshot's 2-vector as the float pair the module keeps."""
    x, y = np.asarray(v, dtype=float).tolist()
    return x, y
