"""Streaming HDF5 recording of a run (the trace layout of docs/design.md §5).

The simulator binds every recorded array once (:class:`Series`), then calls
:meth:`Recorder.record` once per recorded tick. ``record`` only copies the bound arrays into a
preallocated row of an in-memory block; whole blocks are appended to the file when the block is
full or ``flush_seconds`` of wall time have passed. In the default ``background=True`` mode a
writer thread compresses and writes the block while the simulation fills a second one (h5py
releases the GIL while HDF5 compresses), so the tick loop pays for the copy only.

The package is split by the parts of that protocol:

* :mod:`~neurosim.record.layout`: what a trace holds: the recorded series, the row types of
  the ``/episodes`` and ``/events`` tables, attribute encoding;
* :mod:`~neurosim.record.stream`: one appendable, chunked, compressed dataset;
* :mod:`~neurosim.record.tracefile`: the file: its datasets, their creation in SWMR mode and
  the commit order of a flush;
* :mod:`~neurosim.record.writer`: the in-memory blocks and the writer thread they go to;
* :mod:`~neurosim.record.recorder`: the :class:`Recorder` that ties them (the per-tick hot
  path, the queued episodes and events, the handoff of full blocks);
* :mod:`~neurosim.record.repair`: the writer's lock, and the repair of a killed run's file.

Names with a leading underscore are internal to the package.

Crash safety
------------
The file is written in HDF5 SWMR mode (the 1.10 file format, :data:`~.layout.LIBVER`): every
group, dataset and attribute is created first, then ``swmr_mode`` is switched on and the
datasets are only resized and appended to. A writer killed at any moment (even by SIGKILL)
leaves a file that opens with ``swmr=True`` and holds every row up to the last completed
flush; :mod:`~neurosim.record.repair` makes it a plain, closed file (``neurosim repair``, and
:class:`neurosim.trace.Trace` before it reads one). Three properties of HDF5 SWMR shape the
design; each is pinned by a test in ``tests/test_record.py``:

* attributes created after the switch are not seen by readers and are lost if the writer is
  killed, so all attributes are written before it and :meth:`Recorder.close` reopens the file
  normally to add the closing attributes;
* variable-length strings written after the switch are unreadable after a kill (their global
  heap is not flushed with the dataset), so the ``/episodes`` and ``/events`` tables use
  fixed-length UTF-8 fields;
* a killed file still carries the "open for SWMR write" flag, so it only opens in SWMR-read mode
  until it is repaired.

SWMR orders the writes *within* one dataset, not across datasets. Each flush therefore appends
to the series first and to ``/time`` and then ``/ticks`` last, flushing each dataset before the
next; ``/ticks`` is the commit record: at any moment every series on disk holds at least
``len(/ticks)`` rows, and after a normal close exactly that many. Readers take ``len(/ticks)``
(``len(/episodes)`` for per-episode series) as the number of complete rows.
"""

from .layout import FORMAT, FORMAT_VERSION, EpisodeSeries, Series
from .recorder import Recorder

__all__ = ["Series", "EpisodeSeries", "Recorder", "FORMAT", "FORMAT_VERSION"]
