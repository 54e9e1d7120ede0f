"""Events from groups: a row of ``/events`` each time a group's activity rises past a threshold.

Modules emit events themselves (``ctx.emit``); circuits cannot, so ``record.events`` lists
detectors: when the largest ``act`` of ``group`` reaches ``threshold`` after having been below
it (a rising edge, checked every tick, whether or not the tick is recorded), an event of
``kind`` is written with the cells of ``group`` and of each ``payload`` group that are active
(act > 0) at that tick, e.g. ``{"encounter_id": {"cells": [6], "values": [1.0]}}``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .build import Built


def _active(act: np.ndarray) -> dict:
    cells = np.flatnonzero(act > 0)
    return {"cells": cells.tolist(), "values": act[cells].tolist()}


class EdgeDetector:
    """Detects rising edges of one group's maximum activity (one ``record.events`` entry)."""

    def __init__(self, built: Built, i: int):
        spec = built.spec.record.events[i]
        self.kind = spec.kind
        self.group = spec.group
        self.act = built.groups[spec.group].states["act"]
        self.threshold = spec.threshold
        self.payload = tuple((g, built.groups[g].states["act"]) for g in spec.payload)
        self.above = False

    def step(self, tick: int, episode: int, emit: Callable | None) -> None:
        """Check this tick's activity; call ``emit(tick, episode, kind, payload)`` on an edge."""
        above = bool(self.act.max() >= self.threshold)
        if above and not self.above and emit is not None:
            payload = {self.group: _active(self.act)}
            for name, act in self.payload:
                payload[name] = _active(act)
            emit(tick, episode, self.kind, payload)
        self.above = above
