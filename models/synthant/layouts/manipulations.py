"""Per-episode landmark manipulations: the entries, the carried landmark state, applying them."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import Field, NonNegativeFloat, model_validator

from neurosim.plugin import Params

from .geometry import clearance_gap, distance
from .placement import place
from .resolved import Layout

Vec2 = tuple[float, float]


class Manipulation(Params):
    """One manipulation entry (see :mod:`synthant.layouts` for the YAML form).

    Attributes
    ----------
    run, episode : int, optional
        Apply at one episode: ``run`` counts from 1 (run = episode + 1), ``episode`` from 0.
    from_run, from_episode : int, optional
        Apply at every episode from this one on (for ``displace``), ...
    until_run, until_episode : int, optional
        ... up to and including this one.
    restore : list of str
        Put these landmarks back at their layout positions (and make them present).
    move : dict of str to (float, float)
        Move these landmarks to the given centres (making them present).
    remove : list of str
        Take these landmarks out of the arena.
    displace : list of str
        Re-place these landmarks uniformly at random in the free area, at least ``min_shift``
        (centre distance, 0.5 m) from where they were and with at least ``clearance``
        (rim-to-surface gap, 0.2 m) to walls, obstacles, nest, feeder and the other landmarks;
        drawn from the episode's stream (same seed, same draws). Removed landmarks stay removed.
    max_tries : int
        Rejection-sampling attempts per landmark.
    """

    run: int | None = Field(default=None, ge=1)
    episode: int | None = Field(default=None, ge=0)
    from_run: int | None = Field(default=None, ge=1)
    from_episode: int | None = Field(default=None, ge=0)
    until_run: int | None = Field(default=None, ge=1)
    until_episode: int | None = Field(default=None, ge=0)
    restore: tuple[str, ...] = ()
    move: dict[str, Vec2] = Field(default_factory=dict)
    remove: tuple[str, ...] = ()
    displace: tuple[str, ...] = ()
    min_shift: NonNegativeFloat = 0.5
    clearance: NonNegativeFloat = 0.2
    max_tries: int = Field(default=10_000, ge=1)

    @model_validator(mode="after")
    def _check(self) -> Manipulation:
        starts = [k for k in ("run", "episode", "from_run", "from_episode")
                  if getattr(self, k) is not None]
        if len(starts) != 1:
            raise ValueError("give exactly one of run, episode, from_run, from_episode")
        ends = [k for k in ("until_run", "until_episode") if getattr(self, k) is not None]
        if ends and starts[0] in ("run", "episode"):
            raise ValueError("until_run/until_episode need from_run or from_episode")
        if len(ends) > 1:
            raise ValueError("give at most one of until_run, until_episode")
        if not (self.restore or self.move or self.remove or self.displace):
            raise ValueError("a manipulation needs restore, move, remove or displace")
        return self

    def names(self) -> list[str]:
        """All landmark names the entry refers to."""
        return [*self.restore, *self.move, *self.remove, *self.displace]

    def applies(self, episode: int) -> bool:
        """Whether the entry acts at the start of (0-based) ``episode``."""
        if self.run is not None:
            return episode == self.run - 1
        if self.episode is not None:
            return episode == self.episode
        if self.from_episode is not None:
            first = self.from_episode
        else:
            assert self.from_run is not None  # the validator requires one start
            first = self.from_run - 1
        if episode < first:
            return False
        if self.until_episode is not None:
            return episode <= self.until_episode
        if self.until_run is not None:
            return episode <= self.until_run - 1
        return True


@dataclass
class LandmarkState:
    """Where the landmarks are now; carried from episode to episode.

    Attributes
    ----------
    positions : numpy.ndarray
        ``(L, 2)`` current centres (kept while a landmark is removed, for ``displace``).
    present : numpy.ndarray
        ``(L,)`` bool: whether each landmark is in the arena.
    """

    positions: np.ndarray
    present: np.ndarray

    @classmethod
    def from_layout(cls, layout: Layout) -> LandmarkState:
        """All landmarks present at their layout positions."""
        return cls(layout.positions.copy(), np.ones(len(layout.names), dtype=bool))

    def observed(self) -> np.ndarray:
        """``(L, 2)`` positions with NaN rows for removed landmarks (the trace row)."""
        out = self.positions.copy()
        out[~self.present] = np.nan
        return out


def _pos(p: np.ndarray | None) -> list[float] | None:
    return None if p is None else [float(p[0]), float(p[1])]


def apply_manipulations(
    manipulations: Sequence[Manipulation], episode: int, layout: Layout, state: LandmarkState,
    rng: np.random.Generator,
) -> list[dict[str, Any]]:
    """Apply every entry that acts at ``episode`` to ``state`` (in place).

    Parameters
    ----------
    manipulations : sequence of Manipulation
        The entries, applied in list order.
    episode : int
        0-based episode index.
    layout : Layout
        The arena (layout positions for ``restore``, geometry for ``displace``).
    state : LandmarkState
        Modified in place.
    rng : numpy.random.Generator
        The episode's stream for ``displace``.

    Returns
    -------
    list of dict
        One event payload per change: ``landmark``, ``action`` (restore, move, remove,
        displace), ``previous`` and ``position`` (``[x, y]`` or None when absent).
    """
    index = {n: j for j, n in enumerate(layout.names)}
    events: list[dict[str, Any]] = []

    def change(name, action, present, position=None):
        # set landmark ``name`` (to ``position``, if given) and record the event
        j = index[name]
        was, before = bool(state.present[j]), state.positions[j].copy()
        if position is not None:
            state.positions[j] = position
        state.present[j] = present
        events.append({
            "landmark": name, "action": action,
            "previous": _pos(before) if was else None,
            "position": _pos(state.positions[j]) if present else None,
        })

    for m in manipulations:
        if not m.applies(episode):
            continue
        for name in m.restore:
            change(name, "restore", True, layout.positions[index[name]])
        for name, xy in m.move.items():
            change(name, "move", True, xy)
        for name in m.remove:
            change(name, "remove", False)
        for name in m.displace:
            j = index[name]
            if state.present[j]:  # removed landmarks stay removed
                change(name, "displace", True, displace_one(
                    layout, state, j, m.min_shift, m.clearance, rng, m.max_tries))
    return events


def displace_one(layout: Layout, state: LandmarkState, j: int, min_shift: float,
                 clearance: float, rng: np.random.Generator, max_tries: int) -> np.ndarray:
    """Draw a new centre for landmark ``j``: uniform over the arena, rejection-sampled.

    The new centre is at least ``min_shift`` from the current one and its rim keeps at least
    ``clearance`` from walls, obstacles, nest, feeder and the other present landmarks.
    """
    r = float(layout.radii[j])
    old = state.positions[j].copy()
    others = np.array([k for k in range(len(layout.names)) if k != j and state.present[k]],
                      dtype=int)
    op, orad = state.positions[others], layout.radii[others]
    lo = r + clearance

    def sample():
        return np.array([rng.uniform(lo, layout.width - lo), rng.uniform(lo, layout.height - lo)])

    def ok(q):
        return distance(q, old) >= min_shift and clearance_gap(layout, q, r, op, orad) >= clearance

    return place(sample, ok, max_tries, f"landmark {layout.names[j]}")
