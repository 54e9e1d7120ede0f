"""The plan of a sweep: the ``--seeds`` and ``--set`` grammar and the list of runs.

Nothing here runs anything: :func:`plan` turns seeds and a grid of values into named runs,
which :func:`neurosim.sweep.sweep` validates and hands to the driver.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import re
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from ..errors import ConfigError, Location

__all__ = ["grid_texts", "parse_grid", "parse_seeds", "plan", "split_values"]


def parse_seeds(text: str | int | Iterable[int]) -> list[int]:
    """Parse a seed selection: ``A:B`` (A ≤ seed < B), ``7``, or a comma list of those.

    Parameters
    ----------
    text : str, int or iterable of int
        The ``--seeds`` text; an int or an iterable of ints is taken as is.

    Returns
    -------
    list of int
        The seeds, in the given order, without repeats.

    Raises
    ------
    ConfigError
        For a malformed, negative or empty selection.
    """
    where = Location(f"<command line> --seeds {text}")
    if isinstance(text, bool):  # a bool is an int to Python, never a seed
        raise ConfigError("seeds must be non-negative integers", where)
    if isinstance(text, int):
        items: list[int] = [text]
    elif isinstance(text, str):
        items = []
        for part in text.split(","):
            part = part.strip()
            m = re.fullmatch(r"(\d+)\s*:\s*(\d+)|(\d+)", part)
            if m is None:
                raise ConfigError(f"bad seed selection '{part}': expected A:B (A <= seed < B), "
                                  "a seed, or a comma list of those", where)
            if m.group(3) is not None:
                items.append(int(m.group(3)))
            else:
                a, b = int(m.group(1)), int(m.group(2))
                if b <= a:
                    raise ConfigError(f"empty seed range {a}:{b} (A:B means A <= seed < B)",
                                      where)
                items.extend(range(a, b))
    else:
        items = list(text)
        if any(not isinstance(s, int) or isinstance(s, bool) or s < 0 for s in items):
            raise ConfigError("seeds must be non-negative integers", where)
    if not items:
        raise ConfigError("no seeds given", where)
    return list(dict.fromkeys(items))


def split_values(text: str) -> list[str]:
    """Split the value part of ``--set KEY=V1,V2`` on commas outside brackets and quotes.

    Parameters
    ----------
    text : str
        The text after ``=``.

    Returns
    -------
    list of str
        The value texts (stripped). ``"[1,2],[3]"`` gives ``["[1,2]", "[3]"]``; ``"a"`` gives
        ``["a"]``; ``""`` gives ``[""]``.
    """
    values, depth, quote, start = [], 0, None, 0
    for i, ch in enumerate(text):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth = max(0, depth - 1)
        elif ch == "," and depth == 0:
            values.append(text[start:i].strip())
            start = i + 1
    values.append(text[start:].strip())
    return values


def parse_grid(sets: Sequence[str]) -> dict[str, list[str]]:
    """Parse ``--set KEY=V1,V2`` options into ``{KEY: [value text, ...]}``.

    Parameters
    ----------
    sets : sequence of str
        The ``--set`` texts, in order.

    Returns
    -------
    dict
        Key to the list of its YAML value texts, in the order given (one value: fixed).

    Raises
    ------
    ConfigError
        For a text without ``=``, an empty value in a list, a key given twice, a repeated
        value, or a ``seed`` key (use ``--seeds``).
    """
    grid: dict[str, list[str]] = {}
    for text in sets:
        where = Location(f"<command line> --set {text}")
        if "=" not in text:
            raise ConfigError("a sweep override must look like KEY=VALUE or KEY=V1,V2", where)
        key, value = text.split("=", 1)
        key = key.strip()
        if key == "seed":
            raise ConfigError("sweep seeds with --seeds, not --set seed=...", where)
        if key in grid:
            raise ConfigError(f"key '{key}' is given twice; list its values in one --set "
                              "(KEY=V1,V2)", where)
        values = split_values(value)
        if len(values) > 1 and any(v == "" for v in values):
            raise ConfigError("empty value in a list of values", where)
        if len(set(values)) != len(values):
            raise ConfigError("a value is repeated", where)
        grid[key] = values
    return grid


def grid_texts(grid: Mapping[str, Any] | Sequence[str] | None) -> dict[str, list[str]]:
    """Normalise the Python API's grid to ``{KEY: [YAML text, ...]}``."""
    if grid is None:
        return {}
    if not isinstance(grid, Mapping):
        return parse_grid(list(grid))
    out: dict[str, list[str]] = {}
    for key, values in grid.items():
        if isinstance(values, str) or not isinstance(values, Sequence):
            values = [values]
        texts = [v if isinstance(v, str) else json.dumps(v) for v in values]
        if key == "seed":
            raise ConfigError("sweep seeds with the seeds argument, not a 'seed' grid key")
        if not texts or len(set(texts)) != len(texts):
            raise ConfigError(f"grid key '{key}': give one or more distinct values")
        out[key] = texts
    return out


def _safe(text: str) -> str:
    """Turn a value text into a file-name fragment (no separators, spaces or odd characters)."""
    text = re.sub(r"\s*,\s*", ",", text.strip())
    return re.sub(r"[^A-Za-z0-9._+\-=,\[\]{}]+", "_", text) or "_"


def plan(seeds: Sequence[int], grid: Mapping[str, Sequence[str]]) -> list[dict[str, Any]]:
    """List the runs of a sweep: every seed × every combination of the grid's values.

    Parameters
    ----------
    seeds : sequence of int
        The seeds.
    grid : mapping
        ``{KEY: [YAML value text, ...]}`` as from :func:`parse_grid`.

    Returns
    -------
    list of dict
        Per run, in submission order (seed-major): ``name`` (file stem, unique), ``seed``,
        ``combo`` (index of the parameter combination), ``values`` (``{KEY: TEXT}``) and
        ``overrides`` (the same as ``KEY=TEXT`` strings).
    """
    keys = list(grid)
    swept = [k for k in keys if len(grid[k]) > 1]
    combos = list(itertools.product(*(grid[k] for k in keys)))
    runs: list[dict[str, Any]] = []
    for seed in seeds:
        for ci, combo in enumerate(combos):
            values = dict(zip(keys, combo, strict=True))
            name = "__".join([f"seed{seed:04d}"] + [f"{k}={_safe(values[k])}" for k in swept])
            runs.append({"name": name, "seed": seed, "combo": ci, "values": values,
                         "overrides": [f"{k}={v}" for k, v in values.items()]})
    names = Counter(r["name"] for r in runs)
    for r in runs:  # sanitising may map distinct values to one name (or a name may be long)
        if names[r["name"]] > 1 or len(r["name"]) > 180:
            digest = hashlib.sha1("\n".join(r["overrides"]).encode()).hexdigest()[:8]
            r["name"] = f"{r['name'][:160]}~{digest}"
    return runs
