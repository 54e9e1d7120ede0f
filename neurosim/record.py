"""Streaming HDF5 recording of a run (the trace layout of DESIGN §5).

The simulator binds every recorded array once (:class:`Series`), then calls
:meth:`Recorder.record` once per recorded tick. ``record`` only copies the bound arrays into a
preallocated row of an in-memory block; whole blocks are appended to the file when the block is
full or ``flush_seconds`` of wall time have passed. In the default ``background=True`` mode a
writer thread compresses and writes the block while the simulation fills a second one (h5py
releases the GIL while HDF5 compresses), so the tick loop pays for the copy only.

Crash safety
------------
The file is written in HDF5 SWMR mode (``libver="latest"``): every group, dataset and attribute
is created first, then ``swmr_mode`` is switched on and the datasets are only resized and
appended to. A writer killed at any moment (even by SIGKILL) leaves a file that opens (with
``swmr=True``; :class:`neurosim.trace.Trace` does this) and holds every row up to the last
completed flush. Three properties of HDF5 SWMR shape the design; each is pinned by a test in
``tests/test_record.py``:

* attributes created after the switch are not seen by readers and are lost if the writer is
  killed, so all attributes are written before it and :meth:`Recorder.close` reopens the file
  normally to add the closing attributes;
* variable-length strings written after the switch are unreadable after a kill (their global
  heap is not flushed with the dataset), so the ``/episodes`` and ``/events`` tables use
  fixed-length UTF-8 fields;
* a killed file still carries the "open for SWMR write" flag, so it only opens in SWMR-read mode.

SWMR orders the writes *within* one dataset, not across datasets. Each flush therefore appends
to the series first and to ``/time`` and then ``/ticks`` last, flushing each dataset before the
next; ``/ticks`` is the commit record: at any moment every series on disk holds at least
``len(/ticks)`` rows, and after a normal close exactly that many. Readers take ``len(/ticks)``
(``len(/episodes)`` for per-episode series) as the number of complete rows.

The file is longer than the usual 400 lines because the recorder's hot path, its block handoff,
the writer thread and the commit order above are one protocol, to be read (and changed) together.
"""

from __future__ import annotations

import json
import queue
import threading
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np
from numpy.typing import DTypeLike

from .errors import ConfigError, Location, SimulationError
from .jsonio import json_default

__all__ = ["Series", "EpisodeSeries", "Recorder", "FORMAT", "FORMAT_VERSION"]

FORMAT = "neurosim-trace"
FORMAT_VERSION = 1

#: Target uncompressed chunk size. A chunk is the unit HDF5 compresses and reads.
CHUNK_BYTES = 1 << 20
#: Cap on rows per chunk: each time-based flush recompresses the open (partial) chunk of every
#: dataset, so narrow datasets get shorter chunks to bound that repeated work.
MAX_CHUNK_ROWS = 4096
#: Cap on rows per in-memory block (only reached by very narrow recordings).
MAX_BLOCK_ROWS = 65536
#: gzip level: level 1 is about twice as fast as the default 4 on activity data and compresses
#: it nearly as well (measured: 0.32 vs 0.28 on thresholded rates); gzip is the one filter
#: every HDF5 build has.
GZIP_LEVEL = 1
#: Pending episodes/events that force a flush, so their memory stays bounded too.
MAX_PENDING = 4096

RESERVED = frozenset({"ticks", "time", "episodes", "events"})

#: a queued ``/episodes`` row (index, start_tick, end_tick, outcome) and its per-episode rows
_EpisodeRow = tuple[tuple[int, int, int, bytes], dict[str, np.ndarray]]
#: a queued ``/events`` row: (tick, episode, kind, JSON payload)
_EventRow = tuple[int, int, bytes, bytes]


@dataclass
class Series:
    """An array recorded at every recorded tick, as one row of ``/<path>``.

    Parameters
    ----------
    path : str
        Dataset path below the root, e.g. ``"groups/prox/act"`` or ``"modules/arena/pose"``.
    source : numpy.ndarray
        The array the engine updates in place; it is bound once and copied at every
        :meth:`Recorder.record`. The dataset is shaped ``(T, *source.shape)``.
    dtype : str
        Stored dtype (``"float32"`` for group states); the copy casts to it.
    attrs : dict
        Dataset attributes, e.g. ``{"shape": [8, 1], "neuron_type": "linear_threshold"}``.
    """

    path: str
    source: np.ndarray
    dtype: str = "float32"
    attrs: dict[str, Any] = field(default_factory=dict)


@dataclass
class EpisodeSeries:
    """A per-episode dataset ``/<path>`` of shape ``(E, *row_shape)``, one row per episode.

    Parameters
    ----------
    path : str
        Dataset path, e.g. ``"modules/arena/landmarks"``.
    row_shape : tuple of int
        Shape of one episode's row, e.g. ``(L, 2)`` landmark positions.
    dtype : str
        Stored dtype.
    attrs : dict
        Dataset attributes.
    """

    path: str
    row_shape: tuple[int, ...]
    dtype: str = "float64"
    attrs: dict[str, Any] = field(default_factory=dict)


def utf8_fixed(n_bytes: int) -> np.dtype:
    """Fixed-length UTF-8 string dtype (SWMR-safe, unlike variable-length strings)."""
    return h5py.string_dtype("utf-8", n_bytes)


def episodes_dtype(outcome_bytes: int = 32) -> np.dtype:
    """Row type of the ``/episodes`` table."""
    return np.dtype(
        [
            ("index", "<i8"),
            ("start_tick", "<i8"),
            ("end_tick", "<i8"),
            ("outcome", utf8_fixed(outcome_bytes)),
        ]
    )


def events_dtype(kind_bytes: int = 64, payload_bytes: int = 2048) -> np.dtype:
    """Row type of the ``/events`` table (``payload`` is JSON text)."""
    return np.dtype(
        [
            ("tick", "<i8"),
            ("episode", "<i8"),
            ("kind", utf8_fixed(kind_bytes)),
            ("payload", utf8_fixed(payload_bytes)),
        ]
    )


def _encode_fixed(text: str, size: int, what: str) -> bytes:
    data = str(text).encode("utf-8")
    if len(data) > size:
        # Truncating could cut a UTF-8 sequence or a JSON document in half: refuse instead.
        raise ValueError(f"{what} is {len(data)} bytes of UTF-8; the trace holds at most {size}")
    return data


def to_json(payload: Any) -> str:
    """Encode an event payload (numpy scalars and arrays allowed) as compact JSON."""
    return json.dumps(payload, ensure_ascii=False, separators=(",", ":"), default=json_default)

def attr_value(value: Any) -> Any:
    """Convert a Python value to something h5py stores as an attribute.

    Numbers, strings, booleans and (nested) lists of numbers or of strings are stored natively;
    anything else (mappings, ``None``, ragged lists) is stored as JSON text.
    """
    if isinstance(value, (str, bytes, bool, int, float, np.generic)):
        return value
    if isinstance(value, np.ndarray) and value.dtype.kind in "biufS":
        return value
    if isinstance(value, (list, tuple)) and value:
        try:
            arr = np.asarray(value)
        except ValueError:  # ragged
            arr = None
        if arr is not None and arr.dtype.kind in "biuf":
            return arr
        if arr is not None and arr.dtype.kind == "U" and arr.ndim == 1:
            return [str(v) for v in value]
    return to_json(value)


def _chunk_rows(row_bytes: int) -> int:
    return int(max(1, min(MAX_CHUNK_ROWS, CHUNK_BYTES // max(1, row_bytes))))


class _Stream:
    """One appendable dataset and the number of rows it holds on disk."""

    __slots__ = ("path", "shape", "dtype", "attrs", "chunk_rows", "row_bytes", "ds", "length")

    def __init__(self, path: str, shape: tuple[int, ...], dtype: DTypeLike,
                 attrs: Mapping[str, Any] | None = None) -> None:
        self.path = path
        self.shape = tuple(int(s) for s in shape)
        self.dtype = np.dtype(dtype)
        self.attrs = dict(attrs or {})
        self.row_bytes = int(np.prod(self.shape, dtype=np.int64)) * self.dtype.itemsize
        self.chunk_rows = _chunk_rows(self.row_bytes)
        self.ds: h5py.Dataset | None = None
        self.length = 0

    def create(self, f: h5py.File, compress: bool = True) -> h5py.Dataset:
        opts: dict[str, Any] = {}
        if compress:
            opts = {"compression": "gzip", "compression_opts": GZIP_LEVEL, "shuffle": True}
        self.ds = f.create_dataset(
            self.path,
            shape=(0, *self.shape),
            maxshape=(None, *(n if n > 0 else None for n in self.shape)),
            # HDF5 chunks need positive sizes: an empty row shape (e.g. an arena with no
            # landmarks, rows of shape (0, 2)) gets chunk extents of 1 in the empty axes
            chunks=(self.chunk_rows, *(max(1, n) for n in self.shape)),
            dtype=self.dtype,
            **opts,
        )
        for key, value in self.attrs.items():
            self.ds.attrs[key] = attr_value(value)
        return self.ds

    def append(self, rows: np.ndarray) -> None:
        """Append ``rows`` and flush this dataset to disk.

        When the last chunk on disk is partial, the rows that complete it are written and
        flushed on their own first: rewriting a compressed chunk may move it and free its old
        place, and the chunk index on disk must point to the new place before any later chunk
        of the same write could reuse the old one.
        """
        n = len(rows)
        if n == 0:
            return
        head = (-self.length) % self.chunk_rows
        if 0 < head < n:
            self._extend(rows[:head])
            rows = rows[head:]
        self._extend(rows)

    def _extend(self, rows: np.ndarray) -> None:
        ds = self.ds
        assert ds is not None, "append() before create()"
        start = self.length
        stop = start + len(rows)
        ds.resize(stop, axis=0)
        ds[start:stop] = rows
        ds.flush()
        self.length = stop


class _Block:
    """A preallocated block of rows: ticks, one buffer per series, pending episodes/events."""

    __slots__ = ("ticks", "data", "n", "episodes", "events")

    def __init__(self, rows: int, series: Sequence[_Stream]) -> None:
        self.ticks = np.zeros(rows, dtype=np.int64)
        self.data = [np.zeros((rows, *s.shape), dtype=s.dtype) for s in series]
        self.n = 0
        self.episodes: list[_EpisodeRow] = []
        self.events: list[_EventRow] = []

    @property
    def nbytes(self) -> int:
        return self.ticks.nbytes + sum(b.nbytes for b in self.data)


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
        self._episode_dtype = episodes_dtype(outcome_bytes)
        self._event_dtype = events_dtype(kind_bytes, payload_bytes)
        self._outcome_bytes, self._kind_bytes, self._payload_bytes = (
            outcome_bytes,
            kind_bytes,
            payload_bytes,
        )

        self._series = list(series)
        self._episode_series = list(episode_series)
        seen: set[str] = set()
        for spath in [s.path for s in self._series] + [s.path for s in self._episode_series]:
            p = spath.strip("/")
            if not p or p.split("/")[0] in RESERVED:
                raise ValueError(f"series path {spath!r} is reserved or empty")
            if p in seen:
                raise ValueError(f"series path {spath!r} is recorded twice")
            seen.add(p)
        self._streams: list[_Stream] = []
        for s in self._series:
            src = np.asarray(s.source)
            if src.size == 0:
                raise ValueError(f"series {s.path!r} has no elements")
            self._streams.append(_Stream(s.path.strip("/"), src.shape, s.dtype, s.attrs))
        self._sources = [s.source for s in self._series]
        self._ep_streams = {
            es.path.strip("/"): _Stream(es.path.strip("/"), es.row_shape, es.dtype, es.attrs)
            for es in self._episode_series
        }
        self._ticks = _Stream("ticks", (), np.int64, {"units": "tick"})
        self._time = _Stream("time", (), np.float64, {"units": "s", "dt": self.dt})
        self._episodes = _Stream("episodes", (), self._episode_dtype)
        self._events = _Stream("events", (), self._event_dtype)
        for table in (self._episodes, self._events):
            table.chunk_rows = max(16, min(1024, (64 << 10) // table.dtype.itemsize))
        for st in self._ep_streams.values():
            st.attrs.setdefault("row_index", "/episodes")
        for st in self._streams:
            st.attrs.setdefault("row_index", "/ticks")

        row_bytes = 8 + sum(st.row_bytes for st in self._streams)
        self.block_rows = int(max(1, min(MAX_BLOCK_ROWS, int(buffer_bytes) // row_bytes)))
        n_blocks = 2 if self.background else 1
        self.buffer_nbytes = n_blocks * row_bytes * self.block_rows

        self._clock = time.monotonic  # an attribute so tests can substitute a fake clock
        self._file: h5py.File | None = None
        self._recording = False
        self._closed = False
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None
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
        if self._file is None and not self._closed:
            self.open()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def open(self) -> None:
        """Create (or truncate) the file, write its structure and attributes, start SWMR."""
        if self._closed or self._file is not None:
            raise RuntimeError(f"recorder for {self.path} was already opened")
        max_chunk = max(
            [st.chunk_rows * st.row_bytes for st in (*self._streams, *self._ep_streams.values())]
            + [0]
        )
        try:
            # The chunk cache must hold a dataset's open chunk, or every flush would read it
            # back and decompress it before appending; w0=1 evicts completed chunks first.
            f = h5py.File(
                self.path,
                "w",
                libver="latest",
                rdcc_nbytes=max(1 << 20, 2 * max_chunk),
                rdcc_w0=1.0,
            )
        except OSError as e:
            raise ConfigError(f"cannot create trace file: {e}", Location(str(self.path))) from e
        try:
            for key, value in self.attrs.items():
                f.attrs[key] = attr_value(value)
            self._ticks.create(f)
            time_ds = self._time.create(f)
            self._episodes.create(f)
            self._events.create(f)
            series_ds = [st.create(f) for st in self._streams]
            for st in self._ep_streams.values():
                st.create(f)
            # /time as HDF5 dimension scale of axis 0, for generic viewers (h5web, xarray).
            time_ds.make_scale("time")
            for ds in series_ds:
                ds.dims[0].attach_scale(time_ds)
                ds.dims[0].label = "time"
            for gpath, gattrs in self.group_attrs.items():
                grp = f.require_group(gpath)
                for key, value in gattrs.items():
                    grp.attrs[key] = attr_value(value)
            # From here on only resizes and appends: that is what keeps a killed file valid.
            f.swmr_mode = True
        except BaseException:
            f.close()
            raise
        self._file = f
        self._blocks = [_Block(self.block_rows, self._streams)]
        if self.background:
            self._free: queue.Queue[_Block] = queue.Queue()
            self._work: queue.Queue[_Block | None] = queue.Queue()
            self._free.put(_Block(self.block_rows, self._streams))
            self._thread = threading.Thread(
                target=self._writer, name=f"neurosim-recorder:{self.path.name}", daemon=True
            )
            self._thread.start()
        self._use_block(self._blocks[0])
        self._last_flush = self._clock()
        self._recording = True

    def close(self, attrs: Mapping[str, Any] | None = None) -> None:
        """Flush, stop the writer, close the file and add the closing root ``attrs``.

        SWMR readers do not see attributes created in SWMR mode (and a kill loses them), so the
        file is closed and reopened in normal mode to add ``attrs``. A second call does nothing.

        Parameters
        ----------
        attrs : dict, optional
            Extra root attributes, e.g. ``{"ticks_run": 3000, "status": "ok"}``.
        """
        if self._closed:
            return
        self._closed = True
        self._recording = False
        if self._file is None:
            return
        error: BaseException | None = None
        try:
            self._handoff()
        except BaseException as e:  # still stop the thread and close the file
            error = e
        if self._thread is not None:
            self._work.put(None)
            self._thread.join()
            self._thread = None
        self._file.close()
        self._file = None
        self._blocks = []
        self._block = None
        self._pairs = []
        if error is None and self._error is not None:
            error = self._writer_error()
        if error is not None:
            raise error
        if attrs:
            self._add_root_attrs(attrs)

    def _add_root_attrs(self, attrs: Mapping[str, Any]) -> None:
        try:
            f = h5py.File(self.path, "r+")
        except OSError:
            # A live SWMR reader in another process holds a lock that refuses normal writers.
            # The data are complete and closed; only root attributes change now.
            f = h5py.File(self.path, "r+", locking=False)
        with f:
            for key, value in attrs.items():
                f.attrs[key] = attr_value(value)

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
        if self._thread is not None:
            self._work.join()
        if self._error is not None:
            raise self._writer_error()

    # -- internals ----------------------------------------------------------------------------

    def _use_block(self, block: _Block) -> None:
        block.n = 0
        self._block = block
        self._tick_buf = block.ticks
        self._pairs = list(zip(self._sources, block.data, strict=True))
        self._n = 0

    def _writer_error(self) -> SimulationError:
        err = SimulationError(f"writing trace {self.path} failed: {self._error}")
        err.__cause__ = self._error
        return err

    def _handoff(self) -> None:
        """Pass the current block (and pending tables) to the writer; continue in a free one."""
        self._last_flush = self._clock()
        block = self._block
        assert block is not None, "the block exists from open() to close()"
        if self._n == 0 and not self._pending_events and not self._pending_episodes:
            return
        if self._error is not None:
            raise self._writer_error()
        block.n = self._n
        block.episodes, self._pending_episodes = self._pending_episodes, []
        block.events, self._pending_events = self._pending_events, []
        if self._thread is None:
            try:
                self._write(block)
            except Exception as e:
                self._error = e
                raise self._writer_error() from e
            finally:
                block.episodes = []
                block.events = []
            self._use_block(block)
            return
        self._work.put(block)
        # Blocks while the writer is a full block behind: memory stays at two blocks, and the
        # simulation slows down to the disk's pace instead of queuing rows without limit.
        self._use_block(self._free.get())
        if self._error is not None:
            raise self._writer_error()

    def _writer(self) -> None:
        while True:
            block = self._work.get()
            try:
                if block is None:
                    return
                if self._error is None:  # after a failure the file state is unknown: stop
                    self._write(block)
            except BaseException as e:
                self._error = e
            finally:
                if block is not None:
                    block.episodes = []
                    block.events = []
                    self._free.put(block)
                self._work.task_done()

    def _write(self, block: _Block) -> None:
        """Append a block. The order is the commit protocol described in the module notes."""
        n = block.n
        if n:
            for st, buf in zip(self._streams, block.data, strict=True):
                st.append(buf[:n])
            ticks = block.ticks[:n]
            self._time.append(ticks * self.dt)
            self._ticks.append(ticks)  # last: /ticks says how many rows are complete
        if block.episodes:
            for p, st in self._ep_streams.items():
                st.append(np.stack([copies[p] for _, copies in block.episodes]))
            table = np.array([rec for rec, _ in block.episodes], dtype=self._episode_dtype)
            self._episodes.append(table)
        if block.events:
            self._events.append(np.array(block.events, dtype=self._event_dtype))
