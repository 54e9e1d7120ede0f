"""Streaming a trace's datasets into an export, block by block, in bounded memory.

:class:`DatasetRows` hands hdmf (pynwb's storage layer) the complete rows of one trace dataset
a buffer at a time, so a series of any length is copied through a few megabytes of memory.
:func:`clock` tells whether the recorded ticks are evenly spaced (then a series carries only a
start time and a rate) without reading all of ``/ticks`` at once.
"""

from __future__ import annotations

import math
from typing import Any

import h5py
import numpy as np
from hdmf.data_utils import GenericDataChunkIterator

__all__ = ["DatasetRows", "clock", "BLOCK_ROWS"]

#: ticks read at once where /ticks is scanned for its spacing
BLOCK_ROWS = 1 << 16


class DatasetRows(GenericDataChunkIterator):
    """The first ``n_rows`` rows of a trace dataset (optionally some columns), read as needed.

    Parameters
    ----------
    file : h5py.File or h5py.Group
        Where the dataset is (a trace open in SWMR-read mode).
    path : str
        The dataset, with time first, ``(T, ...)``.
    n_rows : int
        Complete rows, at least 1 (a trace's ``len(/ticks)``; the dataset may hold more
        after a kill).
    columns : int, tuple of int or None
        ``None``: every column; a tuple: those columns of a 2-D dataset, in order; an int: that
        one column, as a 1-D series.
    buffer_mb, chunk_mb : float
        Size of one read from the trace and of one chunk of the written dataset.

    Notes
    -----
    The dataset is opened for each read and closed after it, never held. In SWMR-read mode,
    refreshing a dataset while a second handle of it is open makes that handle read wrong
    chunks (every chunk after the first, or "can't insert duplicate key"; HDF5 2.0.0,
    h5py 3.16), and an export holds several readers of one dataset (e.g. a position and a
    heading of one pose) while the trace refreshes datasets as it is walked.
    """

    def __init__(self, file: h5py.File | h5py.Group, path: str, n_rows: int,
                 columns: int | tuple[int, ...] | None = None, *, buffer_mb: float = 16.0,
                 chunk_mb: float = 1.0) -> None:
        self._file, self._path = file, path
        self._n = int(n_rows)
        self._columns = columns
        source = file[path]
        self._dtype = np.dtype(source.dtype)
        if isinstance(columns, int):
            self._shape: tuple[int, ...] = (self._n,)
        elif columns is None:
            self._shape = (self._n, *source.shape[1:])
        else:
            self._shape = (self._n, len(columns))
        del source
        row_bytes = max(1, self._dtype.itemsize * math.prod(self._shape[1:]))
        # whole rows per chunk and per buffer (a chunk divides its buffer, as hdmf requires)
        chunk_rows = max(1, min(self._n, int(chunk_mb * 2**20) // row_bytes))
        buffer_rows = chunk_rows * max(1, int(buffer_mb / chunk_mb))
        buffer_rows = min(buffer_rows, self._n)  # a whole series may end mid-chunk
        super().__init__(chunk_shape=(chunk_rows, *self._shape[1:]),
                         buffer_shape=(buffer_rows, *self._shape[1:]))

    def _get_data(self, selection: tuple[slice, ...]) -> np.ndarray:
        block = np.asarray(self._file[self._path][selection[0]])
        columns = (slice(None),) + tuple(selection[1:])  # rows as read, columns as asked
        if self._columns is None:
            return block[columns]
        if isinstance(self._columns, int):
            return block[:, self._columns]
        return block[:, list(self._columns)][columns]

    def _get_maxshape(self) -> tuple[int, ...]:
        return self._shape

    def _get_dtype(self) -> np.dtype:
        return self._dtype


def clock(ticks: h5py.Dataset, n_rows: int, dt: float) -> dict[str, Any] | None:
    """Return ``{"starting_time", "rate"}`` if the first ``n_rows`` ticks are evenly spaced.

    Parameters
    ----------
    ticks : h5py.Dataset
        The trace's ``/ticks``.
    n_rows : int
        Complete rows.
    dt : float
        Seconds per tick.

    Returns
    -------
    dict or None
        The start time (s) and rate (Hz) of the rows; ``None`` when the spacing varies (a run
        continued from a checkpoint with another ``record.every``), and the rows then need
        their own timestamps.
    """
    if n_rows == 0:
        return {"starting_time": 0.0, "rate": 1.0 / dt}
    first = int(ticks[0])
    step: int | None = None
    previous = first
    for lo in range(0, n_rows, BLOCK_ROWS):
        block = np.asarray(ticks[lo:min(n_rows, lo + BLOCK_ROWS)], dtype=np.int64)
        gaps = np.diff(np.concatenate(([previous], block)))[1 if lo == 0 else 0:]
        if gaps.size:
            step = int(gaps[0]) if step is None else step
            if np.any(gaps != step):
                return None
        previous = int(block[-1])
    return {"starting_time": first * dt, "rate": 1.0 / (dt * (step or 1))}
