"""What a trace holds: the recorded series, the table row types and the attribute encoding.

:class:`Series` and :class:`EpisodeSeries` declare the per-tick and per-episode datasets; the
``/episodes`` and ``/events`` tables have fixed-length UTF-8 fields (variable-length strings do
not survive a killed SWMR writer, see :mod:`neurosim.record`); :func:`attr_value` turns Python
values into what h5py stores as attributes.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import h5py
import numpy as np

from ..jsonio import json_default

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "LIBVER",
    "RESERVED",
    "EpisodeSeries",
    "Series",
    "attr_value",
    "episodes_dtype",
    "events_dtype",
    "to_json",
    "utf8_fixed",
]

FORMAT = "neurosim-trace"
FORMAT_VERSION = 1

#: HDF5 format bounds of a trace: SWMR needs the 1.10 format; object versions newer than 1.10's
#: (HDF5 2.0 writes its own under ``"latest"``) would make traces unreadable by the HDF5 1.10
#: tools many systems ship (h5dump, HDFView)
LIBVER = ("v110", "latest")

#: top-level names the recorder writes itself; no series may live below them
RESERVED = frozenset({"ticks", "time", "episodes", "events"})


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
