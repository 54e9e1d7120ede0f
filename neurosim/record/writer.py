"""The in-memory blocks of rows and the writer that takes full blocks to the file.

The recorder fills one :class:`_Block` while the :class:`_BlockWriter` writes the previous one.
In background mode there are two blocks, passed between the recorder and a writer thread
through two queues (``work`` to the thread, ``free`` back), so memory stays at two blocks
whatever the run length; in synchronous mode one block is written in the caller and reused.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable, Sequence

import numpy as np

from .stream import _Stream

#: a queued ``/episodes`` row (index, start_tick, end_tick, outcome) and its per-episode rows
_EpisodeRow = tuple[tuple[int, int, int, bytes], dict[str, np.ndarray]]
#: a queued ``/events`` row: (tick, episode, kind, JSON payload)
_EventRow = tuple[int, int, bytes, bytes]


class _Block:
    """A preallocated block of rows: ticks, one buffer per series, pending episodes/events."""

    __slots__ = ("ticks", "data", "n", "episodes", "events")

    def __init__(self, rows: int, series: Sequence[_Stream]) -> None:
        self.ticks = np.zeros(rows, dtype=np.int64)
        self.data = [np.zeros((rows, *s.shape), dtype=s.dtype) for s in series]
        self.n = 0
        self.episodes: list[_EpisodeRow] = []
        self.events: list[_EventRow] = []


class _BlockWriter:
    """Writes blocks with ``write``, in a thread of its own or in the caller.

    Parameters
    ----------
    write : callable
        Appends one block to the file (:meth:`TraceFile.append`).
    rows : int
        Rows per block.
    series : sequence of _Stream
        The per-tick datasets, one buffer of each per block.
    background : bool
        Write in a daemon thread named ``name`` (two blocks) or in :meth:`submit` (one).
    name : str
        The thread's name.

    Attributes
    ----------
    first : _Block
        The block to fill first.
    error : BaseException or None
        The first failure of ``write``; after it the thread writes nothing more (the file's
        state is unknown) but still returns blocks, so the recorder never waits forever.
    error_tick : int or None
        The first tick of the block that failed: the file holds no row from it on.
    """

    def __init__(self, write: Callable[[_Block], None], rows: int, series: Sequence[_Stream],
                 background: bool, name: str) -> None:
        self._write = write
        self.error: BaseException | None = None
        self.error_tick: int | None = None
        self.first = _Block(rows, series)
        self._thread: threading.Thread | None = None
        if background:
            self._free: queue.Queue[_Block] = queue.Queue()
            self._work: queue.Queue[_Block | None] = queue.Queue()
            self._free.put(_Block(rows, series))
            self._thread = threading.Thread(target=self._run, name=name, daemon=True)
            self._thread.start()

    def submit(self, block: _Block) -> _Block:
        """Write ``block`` (or queue it for the thread) and return the block to fill next.

        Raises
        ------
        Exception
            In synchronous mode, what ``write`` raised (also kept in :attr:`error`).
        """
        if self._thread is None:
            try:
                self._write(block)
            except Exception as e:
                self._failed(block, e)
                raise
            finally:
                block.episodes = []
                block.events = []
            return block
        self._work.put(block)
        # Blocks while the writer is a full block behind: memory stays at two blocks, and the
        # simulation slows down to the disk's pace instead of queuing rows without limit.
        return self._free.get()

    def wait(self) -> None:
        """Return when every submitted block is written (at once in synchronous mode)."""
        if self._thread is not None:
            self._work.join()

    def stop(self) -> None:
        """Let the thread write what is queued, then end it."""
        if self._thread is not None:
            self._work.put(None)
            self._thread.join()
            self._thread = None

    def _run(self) -> None:
        while True:
            block = self._work.get()
            if block is None:
                self._work.task_done()
                return
            try:
                if self.error is None:  # after a failure the file state is unknown: stop
                    self._write(block)
            except BaseException as e:
                self._failed(block, e)
            finally:
                block.episodes = []
                block.events = []
                self._free.put(block)
                self._work.task_done()

    def _failed(self, block: _Block, error: BaseException) -> None:
        self.error = error
        if block.n:
            self.error_tick = int(block.ticks[0])
        elif block.events:
            self.error_tick = block.events[0][0]
        elif block.episodes:
            self.error_tick = block.episodes[0][0][2]  # the episode's end tick
