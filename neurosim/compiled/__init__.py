"""The compiled backend: the tick's operations over the flat arrays, as numba kernels.

:mod:`.jit` wraps numba (optional); :mod:`.kernels` is the one interpreter kernel of the tick;
:mod:`.program` lowers operations into its rows; :mod:`.backend` fuses a schedule's
operations into compiled segments (``neurosim.build`` imports it when the backend is
compiled).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from ..errors import ConfigError
from .jit import HAVE_NUMBA, jit

if TYPE_CHECKING:
    from ..spec.schema import SystemSpec

__all__ = ["BACKENDS", "HAVE_NUMBA", "jit", "resolve_backend"]

BACKENDS = ("numpy", "compiled")
#: printed once by the CLI when the default backend falls back to numpy
NO_NUMBA_NOTICE = ("notice: numba is not installed, so the numpy backend runs (slower); "
                   "pip install 'neurosim[compiled]' for the compiled one")


def resolve_backend(name: str | None, spec: SystemSpec) -> str:
    """Return the backend to build with.

    That is ``name`` (``--backend`` or the YAML's ``backend:``), else ``$NEUROSIM_BACKEND``,
    else ``compiled`` when numba imports and ``numpy`` otherwise.

    Raises
    ------
    ConfigError
        An unknown name, or ``compiled`` asked for by name without numba installed.
    """
    env = os.environ.get("NEUROSIM_BACKEND") or None
    chosen = name or env
    if chosen is None:
        return "compiled" if HAVE_NUMBA else "numpy"
    if chosen not in BACKENDS:
        raise ConfigError(f"unknown backend '{chosen}' (choose from {', '.join(BACKENDS)})",
                          *spec.at(("backend",)))
    if chosen == "compiled" and not HAVE_NUMBA:
        raise ConfigError("backend 'compiled' needs numba: pip install 'neurosim[compiled]' "
                          "(or choose backend: numpy)", *spec.at(("backend",)))
    return chosen
