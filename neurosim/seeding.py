"""Independent random streams per component, derived from the one system seed.

A stream is keyed by the component's kind and *name* (not its position in the file), so adding,
removing or reordering other components never changes it.
"""

from __future__ import annotations

import zlib

import numpy as np


def stream(seed: int, kind: str, name: str) -> np.random.Generator:
    """Return the random generator of component ``name`` of ``kind``.

    ``kind`` is e.g. ``"group"`` or ``"prox"``.
    """
    key = zlib.crc32(f"{kind}:{name}".encode())
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(key,))))
