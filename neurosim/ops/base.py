"""Operation: one step of a tick, plain data plus a closure; the state names it declares.

State names, as declared in ``reads``/``writes``/``updates``: ``group.state`` for a group's
state (``a.act``, ``a.exc_in``), ``ring(group)`` for the group's pending inputs in the ring,
``port(process.port)`` for a module's output array, ``module(process)`` for its internal
state, ``synapses(connection).state`` for per-synapse states, ``events`` and ``trace``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

TickStep = Callable[[int], None]
SpecPath = tuple[Any, ...]


def ring(group: str) -> str:
    """Return the state name of a group's pending inputs in the ring."""
    return f"ring({group})"


def port(process: str, name: str) -> str:
    """Return the state name of a module's output port array."""
    return f"port({process}.{name})"


def synapses(connection: str, state: str) -> str:
    """Return the state name of a connection's per-synapse state."""
    return f"synapses({connection}).{state}"


@dataclass(frozen=True)
class Ticks:
    """The ticks an operation acts on: ``first``, ``first + every``, ... up to ``last``."""

    first: int = 0
    last: int | None = None
    every: int = 1

    def meets(self, other: Ticks) -> int | None:
        """Return the first tick both act on, or None when they never coincide."""
        start = max(self.first, other.first)
        ends = [t for t in (self.last, other.last) if t is not None]
        stop = min(ends) if ends else None
        t = self.first + max(0, -(-(start - self.first) // self.every)) * self.every
        # the residues mod other.every repeat after other.every steps of self
        for _ in range(other.every):
            if stop is not None and t > stop:
                return None
            if (t - other.first) % other.every == 0:
                return t
            t += self.every
        return None


@dataclass
class Operation:
    """One step of the tick: plain data plus the closure the loop calls.

    Attributes
    ----------
    name : str
        What ``neurosim schedule`` prints.
    phase : str
        Its phase of the tick (:data:`neurosim.schedule.PHASES`).
    step : callable
        ``step(t)``, run at every tick it is listed at.
    reads, writes, updates : frozenset of str
        The states it reads, assigns (one writer per state and phase) and accumulates into
        (any number of them, e.g. adds into a ring slot).
    sources : tuple of spec paths
        Where in the YAML it comes from (error messages give ``file:line:col`` of these).
    ticks : Ticks or None
        The ticks it acts on when it decides so itself (a stimulus); None: every listed tick.
    what : tuple
        What it computes, as plain data for a backend that replaces the step: ``(kind,
        object)``, e.g. ``("batch", batch)``, ``("linear", block)``, ``("guard", None)``;
        empty when only the step knows (a module, a plugin's operation).
    """

    name: str
    phase: str
    step: TickStep
    reads: frozenset[str] = frozenset()
    writes: frozenset[str] = frozenset()
    updates: frozenset[str] = frozenset()
    sources: tuple[SpecPath, ...] = ()
    ticks: Ticks | None = field(default=None)
    what: tuple[Any, ...] = ()
