"""Selections of a trace's rows for plotting: tick ranges and episodes.

The option values ``--ticks A:B[:S]`` and ``--episodes A:B|I,J,...`` are parsed here, and the
recorded rows are split by episode; a plot kind reads its rows through these.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import ConfigError

__all__ = ["episode_rows", "parse_ticks", "row_slice", "select_episodes"]


def _int_or_none(text: str, opt: str, spec: str) -> int | None:
    """Parse one end of a range (empty: ``None``)."""
    text = text.strip()
    if not text:
        return None
    try:
        return int(text)
    except ValueError:
        raise ConfigError(f"{spec!r} is not a range of integers (A:B)", key=opt) from None


def parse_ticks(spec: str | None, opt: str = "--ticks") -> slice | None:
    """Parse ``A:B`` or ``A:B:S`` (ends optional) into a slice of tick numbers.

    Parameters
    ----------
    spec : str or None
        The option value; ``None`` selects every tick.
    opt : str
        The option's name, for messages.

    Returns
    -------
    slice or None
        ``slice(A, B, S)`` (``A <= tick < B``, every ``S``-th row), or ``None``.

    Raises
    ------
    neurosim.errors.ConfigError
        If ``spec`` is not of that form or ``S`` is not positive.
    """
    if spec is None:
        return None
    parts = str(spec).split(":")
    if len(parts) not in (2, 3):
        raise ConfigError(f"{spec!r} is not a range A:B (or A:B:S)", key=opt)
    start, stop, *rest = (_int_or_none(x, opt, spec) for x in parts)
    step = rest[0] if rest else None
    if step is not None and step < 1:
        raise ConfigError(f"the step of {spec!r} must be a positive number of rows", key=opt)
    return slice(start, stop, step)


def select_episodes(spec: str | None, available: Sequence[int], opt: str = "--episodes"
                    ) -> list[int]:
    """Resolve ``--episodes`` against the episode indices a trace holds.

    Parameters
    ----------
    spec : str or None
        ``None`` (all), ``"A:B"`` (``A <= index < B``; either end may be left out; negative
        ends count from the end like Python slices), ``"I"`` or ``"I,J,..."`` (negative ``I``
        counts from the last episode).
    available : sequence of int
        The episode indices in the trace, in order.
    opt : str
        The option's name, for messages.

    Returns
    -------
    list of int
        The chosen episode indices, in trace order (lists keep their order, duplicates
        dropped).

    Raises
    ------
    neurosim.errors.ConfigError
        If nothing is selected, an index is not in the trace, or ``spec`` does not parse.
    """
    avail = [int(i) for i in available]
    if not avail:
        raise ConfigError("the trace has no episodes", key=opt)
    have = f"the trace has episodes {avail[0]}..{avail[-1]}"
    if spec is None:
        return avail
    spec = str(spec).strip()
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 2:
            raise ConfigError(f"{spec!r} is not a range A:B or a list I,J,...", key=opt)
        lo, hi = (_int_or_none(x, opt, spec) for x in parts)
        n = avail[-1] + 1
        lo = 0 if lo is None else (lo + n if lo < 0 else lo)
        hi = n if hi is None else (hi + n if hi < 0 else hi)
        in_range = [i for i in avail if lo <= i < hi]
        if not in_range:
            raise ConfigError(f"no episode in {spec!r}; {have}", key=opt)
        return in_range
    chosen: list[int] = []
    for item in spec.split(","):
        i = _int_or_none(item, opt, spec)
        if i is None:
            raise ConfigError(f"{spec!r} is not a range A:B or a list I,J,...", key=opt)
        if i < 0:
            i += avail[-1] + 1
        if i not in avail:
            raise ConfigError(f"no episode {item.strip()}; {have}", key=opt)
        if i not in chosen:
            chosen.append(i)
    return chosen


def episode_rows(ticks: np.ndarray, episodes: Sequence[dict[str, Any]]
                 ) -> list[tuple[int, slice]]:
    """Split recorded rows by episode.

    Parameters
    ----------
    ticks : numpy.ndarray
        ``/ticks``: the (sorted) tick of every recorded row.
    episodes : sequence of dict
        ``Trace.episodes``: ``index``, ``start_tick`` and ``end_tick`` (both inclusive).

    Returns
    -------
    list of (int, slice)
        ``(episode index, row slice)`` for every episode, in order. Rows recorded after the
        last complete episode (a run still going, or killed) form one more entry whose index
        follows the last one. Episodes with no recorded row get an empty slice.
    """
    ticks = np.asarray(ticks)
    out: list[tuple[int, slice]] = []
    last_row, next_index = 0, 0
    for e in episodes:
        lo = int(np.searchsorted(ticks, e["start_tick"], "left"))
        hi = int(np.searchsorted(ticks, e["end_tick"], "right"))
        out.append((int(e["index"]), slice(lo, max(lo, hi))))
        last_row, next_index = max(last_row, hi), int(e["index"]) + 1
    if last_row < len(ticks):
        out.append((next_index, slice(last_row, len(ticks))))
    return out


def row_slice(ticks: np.ndarray, sel: slice) -> slice:
    """Rows with ``sel.start <= tick < sel.stop``, every ``sel.step``-th (as ``Trace.group``)."""
    lo = 0 if sel.start is None else int(np.searchsorted(ticks, sel.start, "left"))
    hi = len(ticks) if sel.stop is None else int(np.searchsorted(ticks, sel.stop, "left"))
    return slice(lo, max(lo, hi), sel.step)
