"""Independent random streams per component, derived from the one system seed.

A stream is keyed by the component's kind and *name* (not its position in the file), so adding,
removing or reordering other components never changes it. Further keys (integers or strings)
derive sub-streams, e.g. one per episode of a module: ``stream(seed, "module", "arena",
"episode", 3)``. The same arguments give the same stream, whatever was drawn before.
"""

from __future__ import annotations

import zlib

import numpy as np


def _word(key: int | str) -> int:
    """Map one key to a 32-bit word of the seed sequence's spawn key.

    Integers are kept (non-negative ones below 2**32), strings are hashed; the two are told
    apart by a tag word (see :func:`stream`), so ``3`` and ``"3"`` give different streams.
    """
    if isinstance(key, bool) or not isinstance(key, (int, str)):
        raise TypeError(f"a stream key must be an int or a str, not {type(key).__name__}")
    if isinstance(key, str):
        return zlib.crc32(key.encode())
    if not 0 <= key < 2**32:
        raise ValueError(f"an integer stream key must be in [0, 2**32), not {key}")
    return key


def stream(seed: int, kind: str, name: str, *keys: int | str) -> np.random.Generator:
    """Return the random generator of component ``name`` of ``kind``, or one of its sub-streams.

    Parameters
    ----------
    seed : int
        The system seed.
    kind : str
        The component's kind, e.g. ``"group"``, ``"connection"`` or ``"module"``.
    name : str
        The component's name.
    *keys : int or str
        Further keys naming a sub-stream (none: the component's own stream, unchanged from
        before sub-streams existed).

    Returns
    -------
    numpy.random.Generator
        A fresh generator; equal arguments give equal streams.
    """
    spawn_key = [zlib.crc32(f"{kind}:{name}".encode())]
    for key in keys:
        # a tag word per key keeps ("a", 1) apart from ("a1",) and ints apart from strings
        spawn_key += [1 if isinstance(key, str) else 0, _word(key)]
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=spawn_key)))
