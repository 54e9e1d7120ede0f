"""What a module says about its recorded data for an export: the hook and its answer.

The exporters write every recorded dataset generically (a group state is rate-coded activity, a
module dataset a series of numbers). Only the module knows what its numbers *mean*: that the
first two columns of ``pose`` are a position in metres in the arena's frame, that the third is a
heading, where the fixed sites of its world are, or what per-run measure an analysis wants. A
module class says so in :meth:`neurosim.modules.Module.export_hints`, which returns an
:class:`ExportHints` built from the trace alone (no module is constructed, nothing is run).

The hints are plain data (numpy arrays and strings); this file imports no export library.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from ..trace import Trace

__all__ = [
    "ExportHints",
    "HeadingHint",
    "PointsHint",
    "PositionHint",
    "TrialColumn",
    "module_hints",
]


@dataclass(frozen=True)
class PositionHint:
    """Columns of a per-tick module dataset that are a position (NWB ``SpatialSeries``).

    Parameters
    ----------
    key : str
        The dataset below ``/modules/<module>/``, e.g. ``"pose"``.
    columns : tuple of int
        Which columns are x, y (and z), in that order.
    name : str
        Name of the exported series, e.g. ``"position"``.
    description : str
        What the position is of.
    reference_frame : str
        Origin and axes, e.g. ``"arena frame: origin at the arena's corner, x along its width"``.
    unit : str
        Unit of the stored numbers (``"meters"`` for NWB's conversion to SI).
    """

    key: str
    columns: tuple[int, ...]
    name: str
    description: str
    reference_frame: str
    unit: str = "meters"


@dataclass(frozen=True)
class HeadingHint:
    """A column of a per-tick module dataset that is a heading (NWB ``CompassDirection``).

    Parameters
    ----------
    key : str
        The dataset below ``/modules/<module>/``.
    column : int
        The heading's column.
    name, description, reference_frame : str
        As for :class:`PositionHint` (the frame says from where and in which sense the angle
        is counted).
    unit : str
        ``"radians"`` or ``"degrees"``.
    """

    key: str
    column: int
    name: str
    description: str
    reference_frame: str
    unit: str = "radians"


@dataclass(frozen=True)
class PointsHint:
    """Named positions: fixed sites of the world, or positions per episode (a table).

    Parameters
    ----------
    name : str
        Table name, e.g. ``"sites"`` or ``"landmarks"``.
    description, reference_frame : str
        What the points are, and their frame.
    labels : list of str
        One label per point.
    positions : numpy.ndarray
        ``(P, 2)`` for fixed points or ``(E, P, 2)`` per episode (NaN where a point is absent
        in an episode).
    radii : numpy.ndarray, optional
        ``(P,)`` radius of each point's disc (same unit).
    key : str, optional
        The per-episode module dataset the positions come from; the exporter then writes it
        only as this table, not a second time as a generic per-episode column.
    unit : str
        Unit of positions and radii.
    """

    name: str
    description: str
    reference_frame: str
    labels: list[str]
    positions: np.ndarray
    radii: np.ndarray | None = None
    key: str | None = None
    unit: str = "meters"

    @property
    def per_episode(self) -> bool:
        """Whether the positions have one row per episode."""
        return self.positions.ndim == 3


@dataclass(frozen=True)
class TrialColumn:
    """A per-episode value a module offers to the trials table.

    Parameters
    ----------
    name : str
        Column name, e.g. ``"resolution_time"``.
    description : str
        What it is, with its unit.
    values : numpy.ndarray
        One value per complete episode (``(E,)``, or ``(E, ...)``).
    """

    name: str
    description: str
    values: np.ndarray


@dataclass
class ExportHints:
    """What one module says about its recorded data (all parts optional).

    Attributes
    ----------
    positions : list of PositionHint
        Per-tick positions (behaviour).
    headings : list of HeadingHint
        Per-tick headings (behaviour).
    points : list of PointsHint
        Fixed and per-episode named positions.
    trial_columns : list of TrialColumn
        Per-episode measures for the trials table.
    units : dict of str to str
        Unit of other recorded datasets, by key (default ``"a.u."``).
    descriptions : dict of str to str
        Description of other recorded datasets, by key.
    """

    positions: list[PositionHint] = field(default_factory=list)
    headings: list[HeadingHint] = field(default_factory=list)
    points: list[PointsHint] = field(default_factory=list)
    trial_columns: list[TrialColumn] = field(default_factory=list)
    units: dict[str, str] = field(default_factory=dict)
    descriptions: dict[str, str] = field(default_factory=dict)

    def claimed(self) -> set[str]:
        """Keys written through a hint in full (the generic export skips them).

        A per-tick dataset is claimed when its columns are all covered by positions and
        headings; a per-episode one when a :class:`PointsHint` names it as its ``key``.
        """
        covered: dict[str, set[int]] = {}
        for p in self.positions:
            covered.setdefault(p.key, set()).update(p.columns)
        for h in self.headings:
            covered.setdefault(h.key, set()).add(h.column)
        keys = {key for key, cols in covered.items() if cols == set(range(max(cols) + 1))}
        return keys | {p.key for p in self.points if p.key is not None}


def module_hints(trace: Trace) -> dict[str, ExportHints]:
    """Ask each recorded module's class for its :class:`ExportHints`.

    The plugins the trace's system lists are loaded first; a module whose type cannot be found
    (its plugin is not installed) is exported generically, with a note on stderr.

    Parameters
    ----------
    trace : Trace
        The trace.

    Returns
    -------
    dict of str to ExportHints
        By module (process) name, for every module folder of the trace.
    """
    from ..plot import load_trace_plugins
    from ..types.registry import MODULES

    failed = load_trace_plugins(trace)
    for name, why in failed.items():
        print(f"note: plugin {name!r} not loaded ({why}); its modules are exported generically",
              file=sys.stderr)
    out: dict[str, ExportHints] = {}
    for name in trace.modules:
        type_name = trace.dataset_attrs(f"modules/{name}").get("module_type")
        if isinstance(type_name, str) and type_name in MODULES:
            out[name] = MODULES.get(type_name).export_hints(trace, name)
        else:
            out[name] = ExportHints()
    return out
