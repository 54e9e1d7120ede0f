"""JSON for results files and event payloads: one encoder default, one atomic file write.

:func:`json_default` is the ``default=`` of every ``json.dumps`` in neurosim (event payloads in
traces, sweep summaries, reproduction results): numpy values become Python numbers and lists,
sets and tuples lists, dates ISO text; anything else is an error rather than a silent ``str``.
:func:`write_json` and :func:`write_text` replace a file atomically, so a reader (or a resumed
run) never sees half a file.
"""

from __future__ import annotations

import datetime as dt
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["json_default", "write_json", "write_text"]

#: suffix of the temporary file a write goes to before it replaces the target
PART = ".part"


def json_default(obj: Any) -> Any:
    """Return a JSON-encodable form of ``obj`` (the ``default=`` of :func:`json.dumps`).

    Parameters
    ----------
    obj : Any
        What :mod:`json` cannot encode itself.

    Returns
    -------
    Any
        A Python number for a numpy scalar, a list for an array, set, frozenset or tuple, ISO
        text for a date or datetime.

    Raises
    ------
    TypeError
        For anything else.
    """
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (set, frozenset, tuple)):
        return list(obj)
    if isinstance(obj, dt.date):  # a datetime is a date too
        return obj.isoformat()
    raise TypeError(f"cannot write {type(obj).__name__} as JSON")


def write_text(path: str | Path, text: str) -> None:
    """Replace ``path`` with ``text`` atomically (written to ``PATH.part``, then renamed)."""
    path = Path(path)
    tmp = path.with_name(path.name + PART)
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def write_json(path: str | Path, data: Any, indent: int | None = 1) -> None:
    """Replace ``path`` with ``data`` as JSON (a trailing newline), atomically.

    Parameters
    ----------
    path : str or Path
        The file.
    data : Any
        JSON data; numpy values, sets, tuples and dates as :func:`json_default` converts them.
    indent : int or None
        As for :func:`json.dumps`.
    """
    write_text(path, json.dumps(data, indent=indent, default=json_default) + "\n")
