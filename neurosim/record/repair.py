"""Killed runs' traces: telling a dead writer from a live one, and repairing the file.

A recorder killed in SWMR mode leaves a file that holds every row up to its last flush but
still carries HDF5's "open for write" flags in its superblock: only an SWMR reader opens it,
``h5py.File(path)``, h5dump and HDFView refuse it. HDF5 offers no call that clears the flags
(the ``h5clear`` tool does it with a library-private property), so :func:`repair` copies the
trace: it reads the killed file in SWMR mode, writes a new, ordinary file beside it (every
complete row, the attributes, the ``/time`` dimension scale, root ``status: killed``) and
renames it over the old one, so that at every moment the path holds either the killed file or
the repaired one.

The flags cannot tell a killed writer from a running one, so the recorder holds a lock on its
file from before it creates it until it has closed it (:class:`WriterLock`: an open-file-
description lock of ``fcntl``, which HDF5's own ``flock`` locks do not interfere with, which a
kill releases, and which conflicts with another descriptor of the same process, so a live view
in the writer's process sees it too). A flagged file whose lock is free belongs to a dead
writer. Repairing takes the same lock, so no run can start writing the file meanwhile.
Where ``fcntl`` has no such locks (not Linux), nothing tells a dead writer from a live one:
traces are then never repaired on reading, only by ``neurosim repair``.
"""

from __future__ import annotations

import argparse
import logging
import os
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py

from ..errors import ConfigError, Location
from .layout import LIBVER

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

__all__ = ["RepairResult", "TraceBusy", "WriterLock", "add_parser", "cmd_repair", "needs_repair",
           "repair", "repair_notice", "superblock_offset"]

log = logging.getLogger("neurosim")

_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
#: superblock file-consistency flags (format spec, superblock v3): open for write, for SWMR write
_WRITE_ACCESS, _SWMR_WRITE_ACCESS = 0x01, 0x04
#: ``struct flock`` as Linux lays it out: type, whence, start, length, pid (0 for OFD locks)
_FLOCK = "hhqqi4x"
_OFD = fcntl is not None and hasattr(fcntl, "F_OFD_SETLK")
# Attributes HDF5's dimension-scale API manages; :func:`repair` attaches the scales anew.
_SCALE_ATTRS = frozenset(
    {"CLASS", "NAME", "DIMENSION_LIST", "REFERENCE_LIST", "DIMENSION_LABELS"}
)


def superblock_offset(path: Path) -> int | None:
    """Return where the HDF5 superblock of ``path`` starts, or ``None`` if it is not HDF5.

    The signature sits at byte 0 or after a user block of 512 * 2**k bytes. Unlike
    ``h5py.is_hdf5`` this does not open the file, which fails on a killed writer's file.
    """
    size = path.stat().st_size
    with open(path, "rb") as fh:
        offset = 0
        while offset + 8 <= size:
            fh.seek(offset)
            if fh.read(8) == _HDF5_SIGNATURE:
                return offset
            offset = 512 if offset == 0 else offset * 2
    return None


def needs_repair(path: Path) -> bool:
    """Whether ``path``'s superblock says a writer has it open (or died with it open).

    Only superblocks of version 3 (HDF5 1.10's format, which SWMR needs) carry the flags.
    """
    offset = superblock_offset(path)
    if offset is None:
        return False
    with open(path, "rb") as fh:
        fh.seek(offset + 8)
        head = fh.read(4)  # version, size of offsets, size of lengths, consistency flags
    return len(head) == 4 and head[0] >= 3 and bool(head[3] & (_WRITE_ACCESS | _SWMR_WRITE_ACCESS))


class WriterLock:
    """An exclusive ``fcntl`` open-file-description lock on a trace file, while it is written.

    Parameters
    ----------
    path : Path
        The trace file; :meth:`acquire` creates it (empty) if it does not exist, so the lock
        is held before HDF5 creates or truncates it.

    Notes
    -----
    Where the platform has no open-file-description locks, :meth:`acquire` only opens the file
    and :attr:`supported` is false.
    """

    supported = _OFD

    def __init__(self, path: Path) -> None:
        self.path = path
        self._fd: int | None = None

    def acquire(self) -> bool:
        """Take the lock; return ``False`` (holding nothing) if another descriptor holds it.

        Raises
        ------
        OSError
            If the file cannot be opened for writing.
        """
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
        if _OFD:
            try:
                fcntl.fcntl(fd, fcntl.F_OFD_SETLK, struct.pack(_FLOCK, fcntl.F_WRLCK, 0, 0, 0, 0))
            except OSError:  # EAGAIN or EACCES: a live writer (or a repair) holds it
                os.close(fd)
                return False
        self._fd = fd
        return True

    def release(self) -> None:
        """Release the lock (idempotent)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


class TraceBusy(ConfigError):
    """The trace is being written by a running process (its :class:`WriterLock` is held)."""


@dataclass(frozen=True)
class RepairResult:
    """What :func:`repair` kept: complete rows, episodes and events, and the last tick."""

    rows: int
    episodes: int
    events: int
    last_tick: int | None

    def describe(self) -> str:
        """One line: ``"1234 rows up to tick 1233, 3 episodes, 17 events"``."""
        upto = f" up to tick {self.last_tick}" if self.last_tick is not None else ""
        return f"{self.rows} rows{upto}, {self.episodes} episodes, {self.events} events"


def repair(path: str | Path) -> RepairResult | None:
    """Make a killed run's trace a plain, closed HDF5 file with root ``status: killed``.

    Every complete row (``len(/ticks)``; per-episode series ``len(/episodes)``) is kept,
    and what a killed flush wrote beyond them is left out. The file is replaced atomically.

    Parameters
    ----------
    path : str or Path
        The trace.

    Returns
    -------
    RepairResult or None
        What was kept; ``None`` if the file was closed properly (nothing to repair).

    Raises
    ------
    neurosim.errors.ConfigError
        If a running process is writing the file (:class:`TraceBusy`), or it cannot be read
        or replaced (a read-only directory, or a full disk: the copy needs the trace's size).
    """
    path = Path(path)
    where = Location(str(path))
    if not path.is_file():
        raise ConfigError("no such trace file", where)
    if superblock_offset(path) is None:
        raise ConfigError("not an HDF5 file (expected a neurosim trace)", where)
    if not needs_repair(path):
        return None
    lock = WriterLock(path)
    try:
        if not lock.acquire():
            raise TraceBusy("a running process is writing this trace; repair it once the run "
                            "has ended", where)
    except OSError as e:
        raise ConfigError(f"cannot repair the trace: {e.strerror or e}", where) from e
    tmp = path.with_name(f".{path.name}.repair-{os.getpid()}")
    try:
        result = _copy(path, tmp)
        os.chmod(tmp, path.stat().st_mode & 0o7777)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())  # the data on disk before the name points to them
        os.replace(tmp, path)
        _fsync_dir(path.parent)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise ConfigError(f"cannot repair the trace: {e}", where) from e
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    finally:
        lock.release()
    return result


def repair_notice(path: Path) -> None:
    """Repair a killed run's trace before reading it, saying so in one line on the log.

    Called by :class:`neurosim.trace.Trace`. A trace being written is left alone (it is read
    in SWMR mode), as is one that cannot be repaired here (it is read as it is, after a
    notice saying why). On a platform without the writer's lock nothing is repaired.
    """
    if not WriterLock.supported or not needs_repair(path):
        return
    try:
        result = repair(path)
    except TraceBusy:
        return
    except ConfigError as e:
        log.warning("%s: a killed run's trace, read as it is (%s)", path, e.message)
        return
    if result is not None:
        log.warning("%s: a killed run's trace, repaired (%s kept, status: killed)", path,
                    result.describe())


def _copy(src_path: Path, dst_path: Path) -> RepairResult:
    """Copy the complete rows of the killed trace ``src_path`` into a new file ``dst_path``."""
    with h5py.File(src_path, "r", swmr=True) as src, \
            h5py.File(dst_path, "w", libver=LIBVER) as dst:
        if not isinstance(src.get("ticks"), h5py.Dataset):
            raise ConfigError("not a neurosim trace (it has no /ticks dataset)",
                              Location(str(src_path)))
        rows = _length(src, "ticks")
        lengths = {"/ticks": rows, "/episodes": _length(src, "episodes")}
        for name in src:  # H5Ocopy: chunks are copied as they are stored (no recompression)
            src.copy(src[name], dst, name, without_attrs=True)
        _copy_attrs(src, dst)
        objects: list[tuple[str, Any]] = []
        src.visititems(lambda name, obj: objects.append((name, obj)))
        for name, obj in objects:
            _copy_attrs(obj, dst[name])
            if isinstance(obj, h5py.Dataset) and obj.maxshape and obj.maxshape[0] is None:
                index = _text(obj.attrs.get("row_index", "/ticks"))
                keep = lengths["/ticks"] if name in ("ticks", "time") else lengths.get(index)
                if keep is not None and dst[name].shape[0] > keep:
                    dst[name].resize(keep, axis=0)
        _attach_scales(src, dst, objects)
        dst.attrs["status"] = "killed"
        ticks = dst["ticks"]
        return RepairResult(rows=rows, episodes=lengths["/episodes"],
                            events=_length(src, "events"),
                            last_tick=int(ticks[rows - 1]) if rows else None)


def _length(f: h5py.File, name: str) -> int:
    ds = f.get(name)
    return int(ds.shape[0]) if isinstance(ds, h5py.Dataset) else 0


def _text(value: Any) -> str:
    return value.decode("utf-8", errors="replace") if isinstance(value, bytes) else str(value)


def _copy_attrs(src: h5py.HLObject, dst: h5py.HLObject) -> None:
    for key, value in src.attrs.items():
        if key not in _SCALE_ATTRS:
            dst.attrs[key] = value


def _attach_scales(src: h5py.File, dst: h5py.File, objects: list[tuple[str, Any]]) -> None:
    """Make the scales and attach them as in ``src`` (references cannot be copied across)."""
    datasets = [(n, o) for n, o in objects if isinstance(o, h5py.Dataset)]
    for name, obj in datasets:
        if h5py.h5ds.is_scale(obj.id):
            dst[name].make_scale(_text(obj.attrs.get("NAME", "")))
    for name, obj in datasets:
        if "DIMENSION_LIST" not in obj.attrs:
            continue
        for axis, dim in enumerate(obj.dims):
            for scale in dim.values():
                dst[name].dims[axis].attach_scale(dst[scale.name])
            if dim.label:
                dst[name].dims[axis].label = dim.label


def _fsync_dir(directory: Path) -> None:
    """Make a rename in ``directory`` durable (where directories can be opened)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory descriptors
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - file systems that refuse fsync on directories
        pass
    finally:
        os.close(fd)



def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``neurosim repair`` to the command line's subcommands."""
    p = sub.add_parser(
        "repair", help="make a killed run's trace a plain, closed HDF5 file (status: killed)",
        description="Make the trace of a killed run (which only SWMR readers open) a plain, "
                    "closed HDF5 file that every HDF5 tool opens: every row up to the last "
                    "flush is kept and the root attribute status is set to killed. A trace "
                    "that was closed properly is left as it is; one a running process is "
                    "writing is refused.")
    p.add_argument("traces", nargs="+", metavar="TRACE", help="HDF5 trace file(s)")


def cmd_repair(args: argparse.Namespace) -> int:
    """Repair killed runs' traces (``neurosim repair``); exit 2 if one cannot be repaired."""
    for name in args.traces:
        result = repair(name)
        if result is None:
            print(f"{name}: closed properly, nothing to repair")
        else:
            print(f"{name}: repaired, {result.describe()} kept, status: killed")
    return 0
