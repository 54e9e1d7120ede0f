"""Events from groups: a row of ``/events`` each time a group's activity rises past a threshold.

Modules emit events themselves (``ctx.emit``); circuits cannot, so ``record.events`` lists
detectors: when the largest ``act`` of ``group`` reaches ``threshold`` after having been below
it (a rising edge, checked every tick, whether or not the tick is recorded), an event of
``kind`` is written with the cells of ``group`` and of each ``payload`` group that are active
(act > 0) at that tick, e.g. ``{"encounter_id": {"cells": [6], "values": [1.0]}}``.
A detector is the ``DetectEdge`` operation of the tick's events phase (docs/design.md §3);
its events wait in :attr:`EdgeDetector.pending` until the end of the tick hands them to the
recorder with the episode they belong to.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .ops import Operation

if TYPE_CHECKING:
    from .build import Built

Payload = dict[str, dict[str, list[Any]]]


def _active(act: np.ndarray) -> dict[str, list[Any]]:
    cells = np.flatnonzero(act > 0)
    return {"cells": cells.tolist(), "values": act[cells].tolist()}


class EdgeDetector:
    """Detects rising edges of one group's maximum activity (one ``record.events`` entry)."""

    def __init__(self, built: Built, i: int):
        spec = built.spec.record.events[i]
        self.index = i
        self.kind = spec.kind
        self.group = spec.group
        self.act = built.groups[spec.group].states["act"]
        self.threshold = spec.threshold
        self.payload = tuple((g, built.groups[g].states["act"]) for g in spec.payload)
        self.above = False
        self.pending: list[tuple[int, str, Payload]] = []  # (tick, kind, payload)

    def step(self, tick: int) -> None:
        """Check this tick's activity; on a rising edge add an event to :attr:`pending`."""
        above = bool(self.act.max() >= self.threshold)
        if above and not self.above:
            payload = {self.group: _active(self.act)}
            for name, act in self.payload:
                payload[name] = _active(act)
            self.pending.append((tick, self.kind, payload))
        self.above = above

    def operation(self) -> Operation:
        """Return the ``DetectEdge`` operation that runs this detector every tick."""
        reads = frozenset({f"{self.group}.act"} | {f"{g}.act" for g, _ in self.payload})
        return Operation(f"DetectEdge({self.kind}: {self.group} >= {self.threshold:g})",
                         "events", self.step, reads, updates=frozenset({"events"}),
                         sources=(("record", "events", self.index),))
