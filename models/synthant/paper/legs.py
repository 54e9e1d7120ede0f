"""Running an experiment in legs: one ``neurosim run`` per protocol phase, chained by checkpoints.

A leg is the library form of ``neurosim run SYSTEM --seed S --set ... -o TRACE --checkpoint C
[--restore R]``: the experiments use it to branch one state into several conditions (b) or to
extend a phase until a precondition holds (a).
"""

from __future__ import annotations

from collections.abc import Sequence
from importlib.resources import files
from pathlib import Path

from neurosim.runner import run
from neurosim.simulator import Simulator
from neurosim.spec import load


def experiment(name: str) -> Path:
    """Return the shipped system file of experiment ``name``.

    The repository's ``systems/`` folder is installed as the package data ``synthant.systems``
    (``systems/experiments/<name>.yaml`` and the files it includes), so an installed package
    runs the experiments without the repository tree. When ``synthant`` is imported from a
    repository tree (``models/synthant``), that tree's own ``systems/`` is used: with
    ``PYTHONPATH=.:models`` in another checkout (e.g. a ``git archive`` export), the editable
    install's mapping of ``synthant.systems`` would otherwise hand out the installed tree's
    files beside the export's code. Pass ``system=`` to the experiments' ``run_seed`` to run a
    file of your own instead.
    """
    tree = Path(__file__).resolve().parents[3] / "systems" / "experiments" / f"{name}.yaml"
    if tree.is_file():
        return tree
    # setuptools installs package data as plain files, so the resource is a real path
    return Path(str(files("synthant.systems") / "experiments" / f"{name}.yaml"))


def run_leg(system: str | Path, seed: int, out: str | Path | None,
            overrides: Sequence[str] = (), checkpoint: str | Path | None = None,
            restore: str | Path | None = None) -> Simulator:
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
