"""The trace file: its datasets, their creation in SWMR mode and the commit order of a flush.

See :mod:`neurosim.record` for why everything is created before SWMR is switched on, why the
closing attributes need the file reopened, and why ``/ticks`` is appended last.

A full disk must not cost the rows already written. Before each flush the free space of the
file system is compared with what the flush may need (:class:`DiskFull` if it does not fit):
HDF5 is then never asked to write, and the file closes normally. If a write fails inside HDF5
all the same (another process filled the disk meanwhile), HDF5's caches no longer match the
file, and closing would flush them over the state SWMR kept consistent (measured: a closed
file whose ``/ticks`` had lost every row); the file is then abandoned instead: closed with its
descriptor pointing to ``/dev/null``, so it stays as the failure left it, like a killed run's
(readable, and repaired by ``neurosim repair``).
"""

from __future__ import annotations

import errno
import os
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..errors import ConfigError, Location
from .layout import LIBVER, RESERVED, EpisodeSeries, Series, attr_value
from .repair import WriterLock
from .stream import _Stream
from .writer import _Block

#: Free space a flush leaves for HDF5's metadata and for the close and its attributes.
SPACE_RESERVE = 256 << 10


class DiskFull(OSError):
    """The file system has too little space for the next flush; nothing of it was written."""


def check_output(path: Path) -> None:
    """Refuse an output path that a trace cannot be written to, touching nothing there.

    Raises
    ------
    ConfigError
        If ``path`` is a directory, its directory is missing or not writable, the file exists
        and cannot be written, or a running process is writing it.
    """
    where = Location(str(path))
    parent = path.parent
    if path.is_dir():
        raise ConfigError("the output is a directory (expected a trace file name)", where)
    if not parent.is_dir():
        what = "is not a directory" if parent.exists() else "does not exist"
        raise ConfigError(f"the output directory {parent} {what}", where)
    try:  # permissions, read-only mounts and ACLs alike: the one test is to write there
        fd, probe = tempfile.mkstemp(prefix=".neurosim-probe-", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise ConfigError(f"cannot write in the output directory {parent}: {e.strerror or e}",
                          where) from e
    if path.exists():
        lock = WriterLock(path)
        try:
            free = lock.acquire()  # opens the file for writing without truncating it
        except OSError as e:
            raise ConfigError(f"cannot write the output file: {e.strerror or e}", where) from e
        lock.release()
        if not free:
            raise ConfigError("a running process is writing this trace", where)


class _TraceFile:
    """The datasets of one trace and the HDF5 file they live in.

    Parameters
    ----------
    path : Path
        The file; created (or truncated) by :meth:`open`.
    attrs : dict
        Root attributes, written before SWMR starts.
    series, episode_series : sequence
        The per-tick and per-episode recordings; their paths are checked here.
    group_attrs : dict of str to dict
        Attributes of HDF5 groups, by path without leading or trailing ``/``.
    dt : float
        Seconds per tick: ``/time = /ticks * dt``.
    episode_dtype, event_dtype : numpy.dtype
        Row types of the ``/episodes`` and ``/events`` tables.

    Raises
    ------
    ValueError
        If a series path is empty, reserved or given twice, or a series has no elements.
    """

    def __init__(
        self,
        path: Path,
        attrs: Mapping[str, Any],
        series: Sequence[Series],
        episode_series: Sequence[EpisodeSeries],
        group_attrs: Mapping[str, Mapping[str, Any]],
        dt: float,
        episode_dtype: np.dtype,
        event_dtype: np.dtype,
    ) -> None:
        self.path = path
        self.attrs = attrs
        self.group_attrs = group_attrs
        self.dt = dt
        self.episode_dtype = episode_dtype
        self.event_dtype = event_dtype
        seen: set[str] = set()
        for spath in [s.path for s in series] + [s.path for s in episode_series]:
            p = spath.strip("/")
            if not p or p.split("/")[0] in RESERVED:
                raise ValueError(f"series path {spath!r} is reserved or empty")
            if p in seen:
                raise ValueError(f"series path {spath!r} is recorded twice")
            seen.add(p)
        #: the per-tick datasets, in the order of ``series``
        self.streams: list[_Stream] = []
        for s in series:
            src = np.asarray(s.source)
            if src.size == 0:
                raise ValueError(f"series {s.path!r} has no elements")
            self.streams.append(_Stream(s.path.strip("/"), src.shape, s.dtype, s.attrs))
        #: the per-episode datasets by path
        self.ep_streams = {
            es.path.strip("/"): _Stream(es.path.strip("/"), es.row_shape, es.dtype, es.attrs)
            for es in episode_series
        }
        self._ticks = _Stream("ticks", (), np.int64, {"units": "tick"})
        self._time = _Stream("time", (), np.float64, {"units": "s", "dt": self.dt})
        self._episodes = _Stream("episodes", (), episode_dtype)
        self._events = _Stream("events", (), event_dtype)
        for table in (self._episodes, self._events):
            table.chunk_rows = max(16, min(1024, (64 << 10) // table.dtype.itemsize))
        for st in self.ep_streams.values():
            st.attrs.setdefault("row_index", "/episodes")
        for st in self.streams:
            st.attrs.setdefault("row_index", "/ticks")
        self._file: h5py.File | None = None
        self._lock = WriterLock(path)
        #: set when a write failed inside HDF5: the file is abandoned, not closed
        self._failed = False
        #: uncompressed bytes appended so far (for the compression the space check expects)
        self._raw_bytes = 0

    @property
    def row_bytes(self) -> int:
        """Bytes of one in-memory row: the tick and every per-tick series."""
        return 8 + sum(st.row_bytes for st in self.streams)

    def open(self) -> None:
        """Create (or truncate) the file, write its structure and attributes, start SWMR.

        Raises
        ------
        ConfigError
            If the file cannot be created.
        """
        max_chunk = max(
            [st.chunk_rows * st.row_bytes for st in (*self.streams, *self.ep_streams.values())]
            + [0]
        )
        try:
            # held until the recorder is done: a flagged file without it is a killed run's
            locked = self._lock.acquire()
        except OSError as e:
            raise ConfigError(f"cannot create trace file: {e}", Location(str(self.path))) from e
        if not locked:
            raise ConfigError("a running process is writing this trace", Location(str(self.path)))
        try:
            # The chunk cache must hold a dataset's open chunk, or every flush would read it
            # back and decompress it before appending; w0=1 evicts completed chunks first.
            f = h5py.File(
                self.path,
                "w",
                libver=LIBVER,
                rdcc_nbytes=max(1 << 20, 2 * max_chunk),
                rdcc_w0=1.0,
            )
        except OSError as e:
            self._lock.release()
            raise ConfigError(f"cannot create trace file: {e}", Location(str(self.path))) from e
        try:
            for key, value in self.attrs.items():
                f.attrs[key] = attr_value(value)
            self._ticks.create(f)
            time_ds = self._time.create(f)
            self._episodes.create(f)
            self._events.create(f)
            series_ds = [st.create(f) for st in self.streams]
            for st in self.ep_streams.values():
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
            self._lock.release()
            raise
        self._file = f

    def append(self, block: _Block) -> None:
        """Append a block. The order is the commit protocol described in :mod:`neurosim.record`.

        Raises
        ------
        DiskFull
            If the block may not fit on the file system; nothing was written.
        """
        raw = self._check_space(block)
        try:
            self._append(block)
        except BaseException:
            self._failed = True
            raise
        self._raw_bytes += raw

    def _check_space(self, block: _Block) -> int:
        """Raise :class:`DiskFull` unless the file system has room for ``block`` and a close.

        The estimate: each dataset's partial last chunk as stored (a flush rewrites it
        elsewhere), the new rows compressed as the rows so far were (file bytes per row byte
        appended; 1 before the first flush), twice over, and :data:`SPACE_RESERVE`. An
        estimate too low only means HDF5 meets the full disk itself (the file is then
        abandoned, see the module's docstring). Returns the block's uncompressed bytes.
        """
        parts = [(st, block.n) for st in (*self.streams, self._time, self._ticks)]
        parts += [(st, len(block.episodes)) for st in (self._episodes, *self.ep_streams.values())]
        parts.append((self._events, len(block.events)))
        raw = sum(k * st.row_bytes for st, k in parts)
        if not hasattr(os, "statvfs"):  # pragma: no cover - Windows
            return raw
        ratio = min(1.0, self.path.stat().st_size / self._raw_bytes) if self._raw_bytes else 1.0
        need = SPACE_RESERVE + sum(st.partial_bytes for st, k in parts if k) + int(2 * ratio * raw)
        fs = os.statvfs(self.path.parent)
        free = fs.f_bavail * fs.f_frsize
        if free < need:
            raise DiskFull(errno.ENOSPC, f"{os.strerror(errno.ENOSPC)} ({free} bytes free, the "
                           f"next flush may need {need})", str(self.path))
        return raw

    def _append(self, block: _Block) -> None:
        n = block.n
        if n:
            for st, buf in zip(self.streams, block.data, strict=True):
                st.append(buf[:n])
            ticks = block.ticks[:n]
            self._time.append(ticks * self.dt)
            self._ticks.append(ticks)  # last: /ticks says how many rows are complete
        if block.episodes:
            for p, st in self.ep_streams.items():
                st.append(np.stack([copies[p] for _, copies in block.episodes]))
            table = np.array([rec for rec, _ in block.episodes], dtype=self.episode_dtype)
            self._episodes.append(table)
        if block.events:
            self._events.append(np.array(block.events, dtype=self.event_dtype))

    @property
    def failed(self) -> bool:
        """Whether a write failed inside HDF5 (:meth:`close` then abandons the file)."""
        return self._failed

    def close(self) -> None:
        """Close the file (nothing is written after this but :meth:`add_root_attrs`).

        After a write failed inside HDF5 the file is abandoned instead (see the module's
        docstring): HDF5 closes it with its descriptor on ``/dev/null``, writing nothing.
        """
        f, self._file = self._file, None
        if f is None:
            return
        if self._failed:
            null = os.open(os.devnull, os.O_RDWR)
            try:
                os.dup2(null, f.id.get_vfd_handle())
            finally:
                os.close(null)
        f.close()

    def release(self) -> None:
        """Release the writer's lock: from now on the file may be repaired or rewritten."""
        self._lock.release()

    def add_root_attrs(self, attrs: Mapping[str, Any]) -> None:
        """Reopen the closed file in normal mode and add root attributes."""
        try:
            f = h5py.File(self.path, "r+")
        except OSError:
            # A live SWMR reader in another process holds a lock that refuses normal writers.
            # The data are complete and closed; only root attributes change now.
            f = h5py.File(self.path, "r+", locking=False)
        with f:
            for key, value in attrs.items():
                f.attrs[key] = attr_value(value)
