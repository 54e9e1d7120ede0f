"""SyntheticAnt plugin for neurosim: the arena, the contextual layer, two neuron types, plots.

The package is installed as ``synthant`` (source in ``models/synthant``) and announced through
the ``neurosim.plugins`` entry point ``synthant = "synthant:register"``. It uses the engine only
through :mod:`neurosim.plugin` (the paper's experiments in :mod:`synthant.paper` also run
systems, through the engine's user API).
"""

from __future__ import annotations


def register() -> None:
    """Import the plugin's modules so that their types register themselves.

    Importing is idempotent: registering the same class under its name again is allowed.
    """
    from . import (
        arena,  # noqa: F401  (registers "synthant.arena")
        contextual,  # noqa: F401  (registers "synthant.contextual")
        neurons,  # noqa: F401  (registers "synthant.accumulator", "synthant.product")
        plots,  # noqa: F401  (registers the plot kinds "trajectory", "density")
    )
