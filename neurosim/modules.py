"""External processes (IQR "modules") with declared input and output ports.

A module is a Python object stepped by the simulator once per due tick of its process. It
reads the ``act`` of its input groups (this tick) and writes its output ports, which reach the
target groups as excitatory input on the next tick (docs/iqr.md §1.8). Ports are declared with their
sizes and checked against the groups at build time.

Subclass :class:`Module`, register it with ``@MODULES.register("pkg.name")`` and list the plugin
under ``plugins:`` in the system file.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from .seeding import stream
from .types import base
from .types.base import Params

if TYPE_CHECKING:  # pragma: no cover
    from .export.hints import ExportHints
    from .trace import Trace

#: An event as a module emits it: (tick, episode, kind, payload).
Event = tuple[int, int, str, dict[str, Any]]


@dataclass(frozen=True)
class Port:
    """A module port: ``size`` cells (a group of that many cells connects to it)."""

    size: int
    doc: str = ""


@dataclass
class ModuleContext:
    """What the simulator gives a module: time, randomness and ways to talk back.

    Attributes
    ----------
    name : str
        The process name the module runs in (its trace folder is ``/modules/<name>``).
    dt : float
        Seconds per tick.
    rng : numpy.random.Generator
        The module's own random stream, derived from the system seed.
    seed : int
        The system seed, from which :meth:`stream` derives the named streams.
    tick, episode : int
        Current tick and episode index, kept up to date by the simulator.
    closing : bool
        True during an episode's closing tick: the tick after the one in which a module
        called :meth:`end_episode`. It runs all its phases (every module sees the inputs its
        groups carry from the tick before); a module may hold still in it (the arena does
        not move the robot). The episode ends after it.
    peers : Mapping of str to Module
        Every module of the system by process name (read-only), set by the build once all
        modules exist: available in :meth:`Module.init` and later, not in ``__init__``. A
        module may read the facts another one publishes (e.g. the arena's geometry).
    """

    name: str
    dt: float
    rng: np.random.Generator
    seed: int = 0
    tick: int = 0
    episode: int = 0
    outcome: str | None = None
    closing: bool = False
    events: list[Event] = field(default_factory=list)
    peers: Mapping[str, Module] = field(default_factory=lambda: MappingProxyType({}))

    def stream(self, name: str, *keys: int | str) -> np.random.Generator:
        """Return the module's random stream ``name`` (with optional sub-keys), e.g. per episode.

        The stream derives from the system seed, the process name, ``name`` and ``keys`` alone:
        the same arguments give the same numbers on every call, whatever was drawn before, and
        different names or keys give independent streams (``ctx.stream("episode", k)``).

        Parameters
        ----------
        name : str
            What the stream is for, e.g. ``"episode"`` or ``"noise"``.
        *keys : int or str
            Further keys, e.g. the episode index (integers in [0, 2**32)).

        Returns
        -------
        numpy.random.Generator
            A fresh generator at the start of that stream.
        """
        return stream(self.seed, "module", self.name, name, *keys)

    def end_episode(self, outcome: str) -> None:
        """Ask the simulator to end the current episode (e.g. ``"goal"``).

        The next tick is the episode's closing tick (see ``closing``); the episode ends after
        it. A request during the closing tick itself is ignored.
        """
        self.outcome = outcome

    def emit(self, kind: str, **payload: Any) -> None:
        """Record an event (a row of ``/events``) at the current tick."""
        self.events.append((self.tick, self.episode, kind, payload))


class Module:
    """Base class of modules.

    Class attributes
    ----------------
    Params : type
        Pydantic model of the ``params:`` mapping (unknown keys are errors).

    Subclasses set ``self.inputs`` and ``self.outputs`` (name → :class:`Port`) in ``__init__``
    from their parameters, and implement :meth:`step`.
    """

    type_name: ClassVar[str]
    Params: ClassVar[type[Params]] = Params

    def __init__(self, params: base.Params, ctx: ModuleContext) -> None:
        self.params = params
        self.ctx = ctx
        self.inputs: dict[str, Port] = {}
        self.outputs: dict[str, Port] = {}

    def init(self, outputs: dict[str, np.ndarray]) -> None:
        """Handle the start of the run (once, before the first tick), given the arrays to write.

        A simulator restoring a checkpoint of a started run calls it as well, then
        :meth:`set_state` and the saved outputs overwrite what it did (its events are dropped).
        """

    def step(self, inputs: dict[str, np.ndarray], outputs: dict[str, np.ndarray]) -> None:
        """Do one update: read ``inputs`` (group act, this tick), write ``outputs`` in place."""
        raise NotImplementedError

    def on_episode_start(self, index: int) -> None:
        """Handle the start of every episode (index 0 first), before its first tick."""

    def on_episode_end(self, index: int, outcome: str) -> dict[str, np.ndarray]:
        """Handle the end of an episode; return per-episode rows to record (name → array)."""
        return {}

    def recordables(self) -> dict[str, np.ndarray]:
        """Return the arrays (updated in place) that are recorded each recorded tick.

        Each is written to ``/modules/<name>/<key>``.
        """
        return {}

    def episode_recordables(self) -> dict[str, tuple[int, ...]]:
        """Shapes of the per-episode rows that :meth:`on_episode_end` returns."""
        return {}

    def trace_attrs(self) -> dict[str, Any]:
        """Attributes written on ``/modules/<name>`` in the trace."""
        return {}

    def dataset_attrs(self) -> dict[str, dict[str, Any]]:
        """Attributes of single recorded datasets, by key (e.g. ``{"landmarks": {...}}``)."""
        return {}

    @classmethod
    def export_hints(cls, trace: Trace, name: str) -> ExportHints:
        """Say what this module's recorded datasets mean, for ``neurosim export`` and friends.

        Called on the class with a finished trace, never on a running module. The default says
        nothing (every dataset is exported generically, unit ``"a.u."``); a module overrides it
        to name its positions and headings, fixed sites, per-episode trial columns, units and
        descriptions (see :mod:`neurosim.export.hints`).

        Parameters
        ----------
        trace : Trace
            The trace being exported.
        name : str
            The process name the module ran in (its datasets are ``/modules/<name>/...``).
        """
        from .export.hints import ExportHints

        return ExportHints()

    def get_state(self) -> Any:
        """Complete picklable state for a checkpoint (by default the instance dict)."""
        return {k: v for k, v in self.__dict__.items() if k not in ("params", "ctx")}

    def set_state(self, state: Any) -> None:
        """Restore what :meth:`get_state` returned."""
        self.__dict__.update(state)

    # --- the live view's panel (neurosim view; neurosim/view/PROTOCOL.md "Panels") --------

    def view_panel(self) -> dict[str, Any] | None:
        """Return the panel this module offers the live view, or None (the default: none).

        A panel is ``{"kind": str, "scene": JSON}``: ``kind`` names how the page draws it (a
        kind the page does not know is shown as JSON) and ``scene`` is what does not change
        from tick to tick (asked once per build). JSON means dicts, lists, str, numbers,
        bools and None (numpy scalars and arrays are converted).
        """
        return None

    def view_state(self) -> Any:
        """Return the panel's small per-frame state (JSON), asked at most ~30 times a second.

        Called between ticks in the simulation's thread; it must only read the module.
        """
        return None

    def view_replay(self, rows: Mapping[str, np.ndarray]) -> Any:
        """Return the panel's per-frame state of a replayed trace (JSON).

        Parameters
        ----------
        rows : mapping of str to numpy.ndarray
            This module's per-tick datasets (``/modules/<name>/<key>``) at the frame's row,
            by key. The module is built from the trace's system, never stepped.
        """
        return None
