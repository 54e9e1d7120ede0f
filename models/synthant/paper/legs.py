"""Running an experiment in legs: one ``neurosim run`` per protocol phase, chained by checkpoints.

A leg is the library form of ``neurosim run SYSTEM --seed S --set ... -o TRACE --checkpoint C
[--restore R]``: the experiments use it to branch one state into several conditions (b) or to
extend a phase until a precondition holds (a).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from neurosim.runner import run
from neurosim.spec import load

#: The repository's systems/ folder (the experiments' YAML files).
SYSTEMS = Path(__file__).resolve().parents[3] / "systems"


def experiment(name: str) -> Path:
    """Return the path of ``systems/experiments/<name>.yaml``."""
    return SYSTEMS / "experiments" / f"{name}.yaml"


def run_leg(system: str | Path, seed: int, out: str | Path | None,
            overrides: Sequence[str] = (), checkpoint: str | Path | None = None,
            restore: str | Path | None = None):
    """Run one leg and return the finished :class:`neurosim.simulator.Simulator`.

    Parameters
    ----------
    system : path
        System YAML file.
    seed : int
        System seed (the same for every leg of a run: a restored leg continues the streams).
    out : path or None
        Trace of this leg (``None``: no trace).
    overrides : sequence of str
        ``KEY=VALUE`` overrides, as ``--set``; ``episodes.count`` is the episode to stop after
        (counted from the start of the whole run, not of the leg).
    checkpoint, restore : path, optional
        Save the final state / start from a saved state.
    """
    spec = load(system, list(overrides), seed=seed)
    if out is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
    return run(spec, out, checkpoint=checkpoint, restore=restore)
