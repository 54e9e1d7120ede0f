"""Experiment (a) protocol and running: training legs until every landmark is met, the test leg."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from neurosim.trace import Trace

from ..legs import experiment, run_leg
from .metrics import metrics

#: the experiment's system file, ``systems/experiments/<NAME>.yaml``
NAME = "landmark_stability"
STABLE = "L10"  # the one landmark the test runs never move
N_TRAIN, MAX_TRAIN, N_TEST = 10, 20, 10
QUICK = {"n_train": 3, "max_train": 3, "n_test": 2}  # the test-suite version


def _phase(total: int, from_run: int, noise_runs: int) -> list[str]:
    """Return a leg's overrides: stop after run ``total``, displace from ``from_run`` on.

    Training route noise covers the first ``noise_runs`` runs.
    """
    return [f"episodes.count={total}",
            f"processes.arena.module.params.manipulations.0.from_run={from_run}",
            f"processes.route_noise.module.params.training_runs={noise_runs}"]


def _seen(trace: Path) -> set[str]:
    with Trace(trace) as t:
        return {e["payload"]["label"] for e in t.events("encounter")}


def run_seed(seed: int, outdir: str | Path, quick: bool = False, *,
             system: str | Path | None = None) -> dict[str, Any]:
    """Run experiment (a) for one seed and return its metrics (see :func:`metrics`).

    Traces ``outdir/landmark_stability_s{seed}_{leg}.h5`` (legs ``train``, ``train11`` ...,
    ``test``); checkpoints are deleted once the next leg has started from them. ``system`` is
    the system file of every leg, by default the shipped ``experiments/landmark_stability.yaml``
    (:func:`synthant.paper.legs.experiment`).
    """
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    n_train, max_train, n_test = ((QUICK["n_train"], QUICK["max_train"], QUICK["n_test"])
                                  if quick else (N_TRAIN, MAX_TRAIN, N_TEST))
    system = system or experiment(NAME)
    stem = out / f"{NAME}_s{seed}"
    never = max_train + n_test + 1  # no displacement during the training legs
    legs, seen = [], set()
    ckpt = Path(f"{stem}_train.ckpt")
    trace = Path(f"{stem}_train.h5")
    run_leg(system, seed, trace, _phase(n_train, never, max_train), checkpoint=ckpt)
    legs.append(trace)
    seen |= _seen(trace)
    names = _landmark_names(trace)
    while not set(names) <= seen and n_train < max_train:
        n_train += 1
        trace, nxt = Path(f"{stem}_train{n_train}.h5"), Path(f"{stem}_train{n_train}.ckpt")
        run_leg(system, seed, trace, _phase(n_train, never, max_train),
                checkpoint=nxt, restore=ckpt)
        ckpt.unlink()
        ckpt = nxt
        legs.append(trace)
        seen |= _seen(trace)
    trace = Path(f"{stem}_test.h5")
    run_leg(system, seed, trace, _phase(n_train + n_test, n_train + 1, n_train),
            restore=ckpt)
    ckpt.unlink()
    legs.append(trace)
    m = metrics(legs, n_train, n_test)
    m.update(seed=seed, traces=[str(p) for p in legs], all_seen_in_training=set(names) <= seen,
             seen_in_training=len(set(names) & seen))
    return m


def _landmark_names(trace: Path) -> list[str]:
    with Trace(trace) as t:
        return list(t.dataset_attrs("/modules/arena/landmarks")["landmark_ids"])
