"""The :class:`Recorder`: the per-tick hot path, queued episodes and events, block handoff."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SimulationError
from .layout import (
    FORMAT,
    FORMAT_VERSION,
    EpisodeSeries,
    Series,
    _encode_fixed,
    episodes_dtype,
    events_dtype,
    to_json,
)
from .tracefile import _TraceFile
from .writer import _Block, _BlockWriter, _EpisodeRow, _EventRow

__all__ = ["Recorder"]

#: Cap on rows per in-memory block (only reached by very narrow recordings).
MAX_BLOCK_ROWS = 65536
#: Pending episodes/events that force a flush, so their memory stays bounded too.
MAX_PENDING = 4096


class Recorder:
    """Streams a run into an HDF5 trace with bounded memory; crash-safe via HDF5 SWMR.

    Parameters
    ----------
    path : str or Path
        The trace file. It is created (or truncated) by :meth:`open`, not here.
    attrs : dict
        Root attributes (``neurosim_version``, ``system_name``, ``seed``, ``dt``, ``created``,
        ``system_yaml`` ...). ``dt``, ``format`` and ``format_version`` are added if absent.
    series : list of Series
        The per-tick recordings. Paths must be unique.
    episode_series : list of EpisodeSeries
        The per-episode recordings (rows passed to :meth:`episode`).
    group_attrs : dict of str to dict
        Attributes of HDF5 groups, e.g. ``{"modules/arena": {"size": [3, 3]}}``.
    dt : float
        Seconds per tick: ``/time = /ticks * dt``.
    flush_seconds : float
        Longest wall time between flushes while rows arrive.
    buffer_bytes : int
        Size of one in-memory block (ticks plus all series). Two blocks exist in background
        mode. Memory is independent of the run length.
    background : bool
        Compress and write in a writer thread (default) or synchronously in :meth:`record`.
    outcome_bytes, kind_bytes, payload_bytes : int
        Widths of the fixed-length UTF-8 fields of ``/episodes`` and ``/events``. Longer values
        raise ``ValueError`` when they are passed in.
    clock : callable
        Wall clock in seconds that times ``flush_seconds`` (default ``time.monotonic``); a
        fake clock makes the flush interval testable without waiting.

    Attributes
    ----------
    block_rows : int
        Rows per in-memory block: a flush happens at least this often.
    buffer_nbytes : int
        Bytes held by the in-memory blocks (fixed at construction).

    Notes
    -----
    Typical use (the simulator does this)::

        with Recorder("run.h5", attrs, series) as rec:   # opens the file
            for tick in range(T):
                ...                                       # update the bound arrays
                rec.record(tick)
            rec.close({"ticks_run": T, "status": "ok"})

    Errors of the writer thread are raised as :class:`~neurosim.errors.SimulationError` by the
    next call that flushes (``record`` at a block boundary, ``flush``, ``close``).

    Memory is ``buffer_nbytes`` plus HDF5's chunk cache (at most two chunks, about 2 MiB, per
    dataset), whatever the run length. When the writer is a whole block behind, ``record``
    waits for it instead of queueing more rows.
    """

    def __init__(
        self,
        path: str | Path,
        attrs: Mapping[str, Any],
        series: Iterable[Series],
        episode_series: Iterable[EpisodeSeries] = (),
        group_attrs: Mapping[str, Mapping[str, Any]] | None = None,
        dt: float = 1 / 30,
        flush_seconds: float = 1.0,
        *,
        buffer_bytes: int = 4 << 20,
        background: bool = True,
        outcome_bytes: int = 32,
        kind_bytes: int = 64,
        payload_bytes: int = 2048,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.path = Path(path)
        self.attrs = dict(attrs)
        self.attrs.setdefault("dt", float(dt))
        self.attrs.setdefault("format", FORMAT)
        self.attrs.setdefault("format_version", FORMAT_VERSION)
        self.group_attrs = {k.strip("/"): dict(v) for k, v in (group_attrs or {}).items()}
        self.dt = float(dt)
        self.flush_seconds = float(flush_seconds)
        self.background = bool(background)
        self._outcome_bytes, self._kind_bytes, self._payload_bytes = (
            outcome_bytes,
            kind_bytes,
            payload_bytes,
        )
        series = list(series)
        self._file = _TraceFile(
            self.path,
            self.attrs,
            series,
            list(episode_series),
            self.group_attrs,
            self.dt,
            episodes_dtype(outcome_bytes),
            events_dtype(kind_bytes, payload_bytes),
        )
        self._sources = [s.source for s in series]
        self._ep_streams = self._file.ep_streams

        row_bytes = self._file.row_bytes
        self.block_rows = int(max(1, min(MAX_BLOCK_ROWS, int(buffer_bytes) // row_bytes)))
        n_blocks = 2 if self.background else 1
        self.buffer_nbytes = n_blocks * row_bytes * self.block_rows

        self._clock = clock
        self._writer: _BlockWriter | None = None  # from open() on
        self._recording = False
        self._closed = False
        self._block: _Block | None = None
        self._n = 0
        self._pairs: list[tuple[np.ndarray, np.ndarray]] = []
        # the current block's tick column (an empty stand-in until open(): record() refuses
        # to run before, and the hot path then needs no None check)
        self._tick_buf = np.zeros(0, dtype=np.int64)
        self._pending_episodes: list[_EpisodeRow] = []
        self._pending_events: list[_EventRow] = []
        self._last_flush = 0.0

    # -- life cycle ---------------------------------------------------------------------------

    def __enter__(self) -> Recorder:
        if self._writer is None and not self._closed:
            self.open()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def open(self) -> None:
        """Create (or truncate) the file, write its structure and attributes, start SWMR."""
        if self._closed or self._writer is not None:
            raise RuntimeError(f"recorder for {self.path} was already opened")
        self._file.open()
        self._writer = _BlockWriter(
            self._file.append,
            self.block_rows,
            self._file.streams,
            self.background,
            name=f"neurosim-recorder:{self.path.name}",
        )
        self._use_block(self._writer.first)
        self._last_flush = self._clock()
        self._recording = True

    def close(self, attrs: Mapping[str, Any] | None = None) -> None:
        """Flush, stop the writer, close the file and add the closing root ``attrs``.

        SWMR readers do not see attributes created in SWMR mode (and a kill loses them), so the
        file is closed and reopened in normal mode to add ``attrs``. A second call does nothing.
        After a failed write the writer's error is raised; ``attrs`` are still added when the
        failure left the file closable (a full disk seen before the flush), not when HDF5
        failed inside a write (the file is then abandoned as it is, see
        :mod:`neurosim.record.tracefile`).

        Parameters
        ----------
        attrs : dict, optional
            Extra root attributes, e.g. ``{"ticks_run": 3000, "status": "ok"}``.
        """
        if self._closed:
            return
        self._closed = True
        self._recording = False
        writer = self._writer
        if writer is None:
            return
        error: BaseException | None = None
        try:
            self._handoff()
        except BaseException as e:  # still stop the thread and close the file
            error = e
        writer.stop()
        try:
            self._file.close()
            self._block = None
            self._pairs = []
            if error is None and writer.error is not None:
                error = self._writer_error()
            if attrs and not self._file.failed:
                try:
                    self._file.add_root_attrs(attrs)
                except OSError:
                    if error is None:
                        raise  # else the writer's error is the one to report
        finally:
            self._file.release()
        if error is not None:
            raise error

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` was called."""
        return self._closed

    # -- hot path -----------------------------------------------------------------------------

    def record(self, tick: int) -> None:
        """Copy every bound source into the next buffer row (the per-tick hot path).

        Flushes when the block is full or ``flush_seconds`` have passed since the last flush
        (``time.monotonic`` costs about 50 ns, so the clock is read at every call).

        Parameters
        ----------
        tick : int
            The tick of this row.
        """
        if not self._recording:
            raise RuntimeError(f"recorder for {self.path} is not open")
        i = self._n
        self._tick_buf[i] = tick
        for src, buf in self._pairs:
            buf[i] = src
        i += 1
        self._n = i
        if i == self.block_rows or self._clock() - self._last_flush >= self.flush_seconds:
            self._handoff()

    @property
    def sources(self) -> list[np.ndarray]:
        """The arrays each row copies, in the order of the series."""
        return list(self._sources)

    def rebind(self, sources: Sequence[np.ndarray]) -> None:
        """Copy each row from ``sources`` from now on: the same series, other arrays.

        For a system rebuilt while it is recorded (the live view's parameter changes): the
        new build's arrays of every series, in the order of :attr:`sources`, each of the
        shape and size of the one it replaces.
        """
        sources = list(sources)
        if len(sources) != len(self._sources) or any(
                np.shape(a) != np.shape(b) for a, b in zip(sources, self._sources, strict=True)):
            raise ValueError("rebind needs one array of the same shape for every series")
        self._sources = sources
        if self._block is not None:
            self._pairs = list(zip(self._sources, self._block.data, strict=True))

    @property
    def free_rows(self) -> int:
        """Rows left in the current block before it is handed to the writer."""
        return self.block_rows - self._n

    def record_rows(self, ticks: np.ndarray, rows: np.ndarray) -> None:
        """Append several rows at once: ``rows[r]`` holds every source's values at ``ticks[r]``.

        The columns of ``rows`` are the sources flattened, in the order of :attr:`sources`
        (the compiled backend gathers them this way). At most :attr:`free_rows` rows.
        """
        if not self._recording:
            raise RuntimeError(f"recorder for {self.path} is not open")
        i, m = self._n, len(ticks)
        if i + m > self.block_rows:
            raise ValueError(f"{m} rows do not fit in the {self.free_rows} left in the block")
        self._tick_buf[i:i + m] = ticks
        col = 0
        for src, buf in self._pairs:
            w = src.size
            buf[i:i + m] = rows[:, col:col + w].reshape((m,) + buf.shape[1:])
            col += w
        self._n = i + m
        if self._n == self.block_rows or self._clock() - self._last_flush >= self.flush_seconds:
            self._handoff()

    def episode(
        self,
        index: int,
        start_tick: int,
        end_tick: int,
        outcome: str,
        rows: Mapping[str, np.ndarray] | None = None,
    ) -> None:
        """Queue one row of ``/episodes`` and of each per-episode series.

        Parameters
        ----------
        index, start_tick, end_tick : int
            Episode number and its first and last tick.
        outcome : str
            E.g. ``"goal"`` or ``"timeout"``.
        rows : dict of str to numpy.ndarray
            Per-episode rows by :class:`EpisodeSeries` path. A missing path is filled with NaN
            (0 for integer dtypes); an unknown path or a wrong shape is a ``ValueError``.
        """
        if not self._recording:
            raise RuntimeError(f"recorder for {self.path} is not open")
        rows = {k.strip("/"): v for k, v in (rows or {}).items()}
        unknown = set(rows) - set(self._ep_streams)
        if unknown:
            raise ValueError(
                f"episode rows for unknown series {sorted(unknown)}; "
                f"declared: {sorted(self._ep_streams)}"
            )
        copies: dict[str, np.ndarray] = {}
        for p, st in self._ep_streams.items():
            if p in rows:
                row = np.asarray(rows[p])
                if row.shape != st.shape:
                    raise ValueError(f"episode row {p!r} has shape {row.shape}, not {st.shape}")
                copies[p] = row.astype(st.dtype, copy=True)
            else:
                fill = np.nan if st.dtype.kind in "fc" else 0
                copies[p] = np.full(st.shape, fill, dtype=st.dtype)
        record = (
            int(index),
            int(start_tick),
            int(end_tick),
            _encode_fixed(outcome, self._outcome_bytes, "episode outcome"),
        )
        self._pending_episodes.append((record, copies))
        self._maybe_flush_pending()

    def event(self, tick: int, episode: int, kind: str, payload: Mapping[str, Any]) -> None:
        """Queue one row of ``/events``; ``payload`` is stored as JSON text.

        Parameters
        ----------
        tick, episode : int
            When it happened.
        kind : str
            E.g. ``"encounter"``; any Unicode text up to ``kind_bytes`` of UTF-8.
        payload : dict
            JSON-serialisable (numpy scalars and arrays are converted).
        """
        if not self._recording:
            raise RuntimeError(f"recorder for {self.path} is not open")
        text = to_json(payload if payload is not None else {})
        self._pending_events.append(
            (
                int(tick),
                int(episode),
                _encode_fixed(kind, self._kind_bytes, "event kind"),
                _encode_fixed(text, self._payload_bytes, f"payload of event {kind!r}"),
            )
        )
        self._maybe_flush_pending()

    def _maybe_flush_pending(self) -> None:
        pending = len(self._pending_events) + len(self._pending_episodes)
        if pending >= MAX_PENDING or self._clock() - self._last_flush >= self.flush_seconds:
            self._handoff()

    def flush(self) -> None:
        """Write everything recorded so far to disk and wait until it is there."""
        if not self._recording:
            raise RuntimeError(f"recorder for {self.path} is not open")
        self._handoff()
        writer = self._writer
        assert writer is not None, "the writer exists while recording"
        writer.wait()
        if writer.error is not None:
            raise self._writer_error()

    # -- internals ----------------------------------------------------------------------------

    def _use_block(self, block: _Block) -> None:
        block.n = 0
        self._block = block
        self._tick_buf = block.ticks
        self._pairs = list(zip(self._sources, block.data, strict=True))
        self._n = 0

    def _writer_error(self) -> SimulationError:
        writer = self._writer
        cause = writer.error if writer is not None else None
        tick = writer.error_tick if writer is not None else None
        # "at tick" also keeps the simulator from appending the (later) tick it noticed it at
        at = f" at tick {tick} (the trace holds the rows before it)" if tick is not None else ""
        err = SimulationError(f"writing trace {self.path} failed{at}: {cause}")
        err.__cause__ = cause
        return err

    def _handoff(self) -> None:
        """Pass the current block (and pending tables) to the writer; continue in a free one."""
        self._last_flush = self._clock()
        block, writer = self._block, self._writer
        assert block is not None and writer is not None, "both exist from open() to close()"
        if self._n == 0 and not self._pending_events and not self._pending_episodes:
            return
        if writer.error is not None:
            raise self._writer_error()
        block.n = self._n
        block.episodes, self._pending_episodes = self._pending_episodes, []
        block.events, self._pending_events = self._pending_events, []
        try:
            following = writer.submit(block)
        except Exception as e:  # synchronous mode: the write failed in this call
            raise self._writer_error() from e
        self._use_block(following)
        if writer.error is not None:
            raise self._writer_error()
