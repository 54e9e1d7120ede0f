"""Traces into the analysis ecosystem: NWB files, xarray datasets, pandas frames.

* :mod:`~neurosim.export.nwb`: :func:`~neurosim.export.nwb.export_nwb`, behind
  ``neurosim export --format nwb`` (the ``nwb`` extra, pynwb);
* :mod:`~neurosim.export.frames`: the labelled arrays and data frames behind
  :meth:`Trace.to_xarray <neurosim.trace.Trace.to_xarray>`,
  :meth:`~neurosim.trace.Trace.events_frame` and :meth:`~neurosim.trace.Trace.episodes_frame`
  (the ``xarray`` extra);
* :mod:`~neurosim.export.hints`: what a module says its datasets mean
  (:meth:`neurosim.modules.Module.export_hints`), shared by both.

Nothing here imports pynwb, xarray or pandas until an export is made, so the command line and
the plugin API load without the extras.
"""

from __future__ import annotations

from .command import add_parser, cmd_export
from .hints import ExportHints, HeadingHint, PointsHint, PositionHint, TrialColumn, module_hints

__all__ = [
    "ExportHints",
    "HeadingHint",
    "PointsHint",
    "PositionHint",
    "TrialColumn",
    "add_parser",
    "cmd_export",
    "module_hints",
]

