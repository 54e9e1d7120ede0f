"""What the contextual memory stores: segments, sequences, events and recalls (model.md §1.5).

Plain dataclasses; the memory (:mod:`synthant.memory.store`) owns and mutates them, and
:func:`hda_path` combines the stored HDA sets of Fig. 3C.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..popcode import decode_vector

#: identity of the goal (feeder) segment that ends every LTM sequence
GOAL = -1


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
    return decode_vector(total) if np.ndim(total) else np.zeros(2)



@dataclass
class Segment:
    """One segment: features, identity, HDA set, positions and DAC trigger (docs/model.md §1.5, F1).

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
        B, G, P = (np.array(d[k], dtype=float) for k in ("B", "G", "P"))
        e = None if d["e"] is None else np.array(d["e"], dtype=float)
        return cls(identity=int(d["identity"]), e=e, B=B, G=G, P=P, run=int(d["run"]),
                   tick=int(d["tick"]), tau=float(d["tau"]), tau_tick=int(d["tau_tick"]))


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
    retracted : bool
        The identity had been found missing in this run and is now seen where memory expects
        it: the missing verdict's decay was undone before this confirmation.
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
    retracted: bool = False


@dataclass(frozen=True)
class Recalled:
    """One recalled segment (l, j): sequence uid, segment index, match and collector."""

    uid: int
    index: int
    identity: int
    match: float  # 1 − ‖e − e_lj‖₁ / dim(e), un-boosted
    collector: float  # match · τ_lj

