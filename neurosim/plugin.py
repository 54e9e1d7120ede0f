"""The plugin API: everything a neurosim plugin imports, from this one module.

A plugin is an installed package announcing itself in the entry-point group
``neurosim.plugins`` with a callable that registers its types, e.g. in ``pyproject.toml``::

    [project.entry-points."neurosim.plugins"]
    mymodel = "mymodel:register"

A system lists the plugins it needs under ``plugins:``; the build then calls ``register()``
(once per process) before it looks up the ``type:`` names. ``register`` imports the plugin's
modules, whose classes register themselves by name in the registries below. Names are
namespaced by the plugin (``"mymodel.arena"``).

What a plugin can add:

Module (external process)
    Subclass :class:`Module`, give it a ``Params`` model (a subclass of :class:`Params`, fields
    typed with :data:`Real`, :func:`Field` and the constrained numbers), set ``self.inputs`` and
    ``self.outputs`` (name -> :class:`Port`) in ``__init__`` and implement ``step``; register
    it with ``@MODULES.register("mymodel.name")``. The :class:`ModuleContext` (``self.ctx``)
    gives the time step, the tick and episode, named random streams
    (``ctx.stream("episode", k)``: the same numbers for the same arguments, independent of what
    was drawn before), the other modules (``ctx.peers``, from ``init`` on), and the ways to talk
    back: ``ctx.end_episode(outcome)`` and ``ctx.emit(kind, **payload)``.
Neuron or synapse type
    Subclass :class:`NeuronType` or :class:`SynapseType` with a ``Params`` model and a
    ``make_step`` that binds the state arrays once (check them with :func:`check_vectors`) and
    returns a :data:`Step` closure; register with ``@NEURONS.register(...)`` or
    ``@SYNAPSES.register(...)``. Patterns, arborizations and functions have their registries too.
Plot kind
    A function ``f(trace, args) -> matplotlib.figure.Figure`` registered with
    ``@plot_kind("kind", plot_option("--bins", "help", type=int, default=100), ...)``: it reads
    the :class:`Trace` and the parsed options ``args`` (``args.bins``), and the options it
    declares appear in ``neurosim plot --help`` while the plugin is installed. Make figures with
    :func:`new_figure`; :func:`select_episodes` and :func:`episode_rows` read ``--episodes``.

Export hints
    A module class may override :meth:`Module.export_hints` to say what its recorded datasets
    mean (positions, headings, named points, per-episode trial columns, units): it returns an
    :class:`ExportHints` of :class:`PositionHint`, :class:`HeadingHint`, :class:`PointsHint`
    and :class:`TrialColumn`, read from the :class:`Trace` alone.

Errors: raise :class:`ConfigError` for bad user input (parameters, options) and
:class:`SimulationError` for a failure during a run; both become one clear CLI message.

Fast kernels: decorate a plain-Python loop over numpy arrays with :func:`jit`; it is compiled
by numba (cached on disk) when numba is installed and runs as written otherwise
(``HAVE_NUMBA`` says which).
"""

from __future__ import annotations

from pydantic import (
    Field,
    NonNegativeFloat,
    NonNegativeInt,
    PositiveFloat,
    PositiveInt,
    field_validator,
    model_validator,
)

from .compiled import HAVE_NUMBA, jit
from .errors import ConfigError, Location, SimulationError
from .export.hints import ExportHints, HeadingHint, PointsHint, PositionHint, TrialColumn
from .modules import Event, Module, ModuleContext, Port
from .plot import (
    PLOTS,
    PlotOption,
    episode_rows,
    new_figure,
    plot_kind,
    plot_option,
    select_episodes,
)
from .trace import Trace
from .types.base import NeuronType, Params, Real, Step, SynapseType, check_vectors
from .types.registry import (
    ARBORIZATIONS,
    FUNCTIONS,
    MODULES,
    NEURONS,
    PATTERNS,
    SYNAPSES,
    Registry,
)

__all__ = [
    "ARBORIZATIONS",
    "FUNCTIONS",
    "HAVE_NUMBA",
    "MODULES",
    "NEURONS",
    "PATTERNS",
    "PLOTS",
    "SYNAPSES",
    "ConfigError",
    "Event",
    "ExportHints",
    "Field",
    "HeadingHint",
    "Location",
    "Module",
    "ModuleContext",
    "NeuronType",
    "NonNegativeFloat",
    "NonNegativeInt",
    "Params",
    "PlotOption",
    "PointsHint",
    "Port",
    "PositionHint",
    "PositiveFloat",
    "PositiveInt",
    "Real",
    "Registry",
    "SimulationError",
    "Step",
    "SynapseType",
    "Trace",
    "TrialColumn",
    "check_vectors",
    "episode_rows",
    "field_validator",
    "jit",
    "model_validator",
    "new_figure",
    "plot_kind",
    "plot_option",
    "select_episodes",
]
