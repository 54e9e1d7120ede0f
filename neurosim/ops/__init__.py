"""The operations a tick is made of (docs/design.md §3).

:mod:`.base` defines :class:`Operation` (plain data plus a ``step(t)`` closure, with declared
reads, writes and updates) and the state names they use; :mod:`.groups`, :mod:`.connections`
and :mod:`.modules` make the operations of each kind. :mod:`neurosim.schedule` orders them
into the tick's list and checks the declarations.
"""

from .base import Operation, SpecPath, Ticks, TickStep, port, ring, synapses
from .connections import propagate_connection, propagate_linear
from .groups import apply_stimulus, check_finite, integrate_batch, read_inputs
from .modules import step_module

__all__ = ["Operation", "SpecPath", "TickStep", "Ticks", "apply_stimulus", "check_finite",
           "integrate_batch", "port", "propagate_connection", "propagate_linear", "read_inputs",
           "ring", "step_module", "synapses"]
