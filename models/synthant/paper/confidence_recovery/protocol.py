"""Experiment (b) protocol and running: run numbers, θ conditions, the legs of one seed."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from neurosim.simulator import Simulator

from .. import legs
from .metrics import MIDDLE, search_from_trace

#: the experiment's system file, ``systems/experiments/<NAME>.yaml``
NAME = "confidence_recovery"
#: dotted key of the search parameters (``--set`` prefix)
SEARCH_KEY = "processes.contextual.module.params.search"
THETAS = (4.0, 8.0, 16.0)
READINGS = ("dwell", "reach", "range")
CASES = ("low_confidence", "missing")


@dataclass(frozen=True)
class Protocol:
    """Run numbers and lengths of one protocol (run = episode index + 1).

    Attributes
    ----------
    train_runs : int
        Unmanipulated runs before the removal (21).
    window : float
        Seconds of con(t) recorded from the search's onset (120).
    first_timeout, timeout : int, optional
        Episode timeouts in ticks; ``None`` keeps the system's (90000, 9000).
    """

    train_runs: int = 21
    window: float = 120.0
    first_timeout: int | None = None
    timeout: int | None = None

    @property
    def remove_run(self) -> int:
        """The run without the middle pair."""
        return self.train_runs + 1

    @property
    def restore_run(self) -> int:
        """The run with the pair restored (the low-confidence case)."""
        return self.train_runs + 2


FULL = Protocol()


#: the test suite's protocol: 2 training runs, removal in run 3, restoration in run 4, short
#: timeouts; not a measurement (the memory has seen the pair once or twice)
QUICK = Protocol(train_runs=2, window=20.0, first_timeout=4500, timeout=900)


def protocol_overrides(p: Protocol) -> list[str]:
    """``--set`` overrides that turn the system into protocol ``p``."""
    out = [f"processes.arena.module.params.manipulations=[{{run: {p.remove_run}, "
           f"remove: [{', '.join(MIDDLE)}]}}, {{run: {p.restore_run}, "
           f"restore: [{', '.join(MIDDLE)}]}}]"]
    if p.first_timeout is not None:
        out.append(f"episodes.first_timeout={p.first_timeout}")
    if p.timeout is not None:
        out.append(f"episodes.timeout={p.timeout}")
    return out


def condition_overrides(theta: float | None, reading: str = "dwell") -> list[str]:
    """``--set`` overrides of one θ condition (``None``: the model's own θ)."""
    th = "null" if theta is None else repr(float(theta))
    # the experiment measures how long con takes to recover at a fixed theta (120 s of con(t)):
    # the shipped cap on a low-confidence search's windows would end it first
    return [f"{SEARCH_KEY}.theta_fixed={th}", f"{SEARCH_KEY}.theta_reading={reading}",
            f"{SEARCH_KEY}.lc_max_windows=null"]


def condition_key(case: str, reading: str, theta: float) -> str:
    """Key of one condition in the per-seed results, e.g. ``low_confidence/reach/16``."""
    return f"{case}/{reading}/{theta:g}"


def run_leg(seed: int, overrides: list[str], out: Path | None, *, restore: Path | None = None,
            checkpoint: Path | None = None, system: str | Path | None = None) -> Simulator:
    """Run one leg of experiment (b) (:func:`synthant.paper.legs.run_leg`).

    ``system`` is the system file, by default the shipped
    ``experiments/confidence_recovery.yaml`` (:func:`synthant.paper.legs.experiment`).

    ``episodes.count`` in ``overrides`` ends the leg; a state saved when that last episode
    ended continues with the next episode's start (episode reset, ``on_episode_start``: the
    arena's manipulation, the memory's new run).
    """
    return legs.run_leg(system or legs.experiment(NAME), seed, out, overrides,
                        checkpoint=checkpoint, restore=restore)


def run_seed(seed: int, outdir: str | Path, quick: bool = False, *,
             overrides: list[str] | tuple[str, ...] = (),
             system: str | Path | None = None) -> dict[str, Any]:
    """Run experiment (b) for one seed; traces and states under ``outdir``.

    Parameters
    ----------
    seed : int
        System seed (arena layout, noise, search streams).
    outdir : str or Path
        The traces (``runs.h5``, ``run22.h5``, one per condition) and states go to
        ``outdir/confidence_recovery_s{seed}/`` (seeds may share ``outdir``, e.g. on Dask).
    quick : bool
        The test suite's shortened protocol (:data:`QUICK`).
    overrides : list of str
        Extra ``--set`` overrides for every leg (a model variant; recorded in the result).
    system : str or Path, optional
        The system file of every leg (default: the shipped one, see :func:`run_leg`).

    Returns
    -------
    dict
        Plain JSON data: ``seed``, ``quick``, ``protocol``, ``curve_t`` (s), ``wall_s`` and
        ``conditions``: :func:`condition_key` → :func:`extract_search` record (plus ``case``,
        ``reading``, ``theta``).
    """
    t_start = time.perf_counter()
    p = QUICK if quick else FULL
    out = Path(outdir) / f"confidence_recovery_s{seed}"
    out.mkdir(parents=True, exist_ok=True)
    base = protocol_overrides(p) + list(overrides)
    s_train, s_removed = out / f"state_run{p.train_runs}.pkl", out / f"state_run{p.remove_run}.pkl"
    run_leg(seed, base + [f"episodes.count={p.train_runs}"], out / "runs.h5",
            checkpoint=s_train, system=system)
    run_leg(seed, base + [f"episodes.count={p.remove_run}"], out / f"run{p.remove_run}.h5",
            restore=s_train, checkpoint=s_removed, system=system)
    conditions: dict[str, Any] = {}
    for case in CASES:
        state, count = (s_removed, p.restore_run) if case == "low_confidence" else (
            s_train, p.remove_run)
        for reading in READINGS:
            for theta in THETAS:
                key = condition_key(case, reading, theta)
                trace = out / f"{key.replace('/', '_')}.h5"
                run_leg(seed, base + [f"episodes.count={count}"]
                        + condition_overrides(theta, reading), trace, restore=state,
                        system=system)
                rec = search_from_trace(trace, episode=count - 1, window=p.window)
                conditions[key] = {"case": case, "reading": reading, "theta": theta, **rec}
    return {"seed": int(seed), "quick": bool(quick), "protocol": asdict(p),
            "overrides": list(overrides),
            "curve_t": list(range(int(p.window) + 1)), "wall_s": time.perf_counter() - t_start,
            "conditions": conditions}
