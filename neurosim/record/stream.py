"""One appendable dataset of a trace: its chunking, compression and append order."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import h5py
import numpy as np
from numpy.typing import DTypeLike

from .layout import attr_value

#: Target uncompressed chunk size. A chunk is the unit HDF5 compresses and reads.
CHUNK_BYTES = 1 << 20
#: Cap on rows per chunk: each time-based flush recompresses the open (partial) chunk of every
#: dataset, so narrow datasets get shorter chunks to bound that repeated work.
MAX_CHUNK_ROWS = 4096
#: gzip level: level 1 is about twice as fast as the default 4 on activity data and compresses
#: it nearly as well (measured: 0.32 vs 0.28 on thresholded rates); gzip is the one filter
#: every HDF5 build has.
GZIP_LEVEL = 1


def _chunk_rows(row_bytes: int) -> int:
    return int(max(1, min(MAX_CHUNK_ROWS, CHUNK_BYTES // max(1, row_bytes))))


class _Stream:
    """One appendable dataset and the number of rows it holds on disk."""

    __slots__ = ("path", "shape", "dtype", "attrs", "chunk_rows", "row_bytes", "ds", "length",
                 "partial_bytes")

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
        #: stored (compressed) bytes of the partial last chunk, which the next append rewrites
        self.partial_bytes = 0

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
        head = stop % self.chunk_rows
        self.partial_bytes = 0 if head == 0 else ds.id.get_chunk_info_by_coord(
            (stop - head, *(0 for _ in self.shape))).size
