"""Shared fixtures of the SyntheticAnt tests."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from neurosim.cli import main

# Three runs with a nearer feeder (1.2 m instead of 2.5 m) keep the random search of the first
# run short; everything else is as shipped.
SHORT_RUNS = (
    "episodes.count=3",
    "episodes.timeout=4000",
    "processes.arena.module.params.arena.feeder_distance=1.2",
    "seed=3",
)


@pytest.fixture(scope="session")
def short_ant_run(tmp_path_factory, request) -> Callable[..., Path]:
    """``run(system, *overrides) -> trace path``: three short foraging runs of a system file.

    ``system`` is a path relative to the repository root; ``overrides`` are ``--set`` values
    applied after the shared ones (:data:`SHORT_RUNS`). Each distinct call is run once per
    session and its trace shared by every test that asks for it.
    """
    root = request.config.rootpath
    traces: dict[tuple[str, ...], Path] = {}

    def run(system: str, *overrides: str) -> Path:
        key = (system, *overrides)
        if key not in traces:
            out = tmp_path_factory.mktemp("ant") / "ant.h5"
            sets = [arg for value in (*SHORT_RUNS, *overrides) for arg in ("--set", value)]
            code = main(["run", str(root / system), "-o", str(out), "--quiet", *sets])
            assert code == 0, f"neurosim run {system} exited with {code}"
            traces[key] = out
        return traces[key]

    return run
