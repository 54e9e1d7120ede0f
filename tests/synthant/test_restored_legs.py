"""A leg restored from a checkpoint continues exactly as the unbroken run (every row, event,
episode and the final state), on both backends: the experiments run in such legs.

The checkpoint is taken where the protocols take it, at an episode's end (the feeder reached,
so the arena's ports still read the feeder contact), and in the middle of an episode.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from neurosim.runner import run
from neurosim.simulator import Simulator
from neurosim.spec import load
from neurosim.trace import Trace

pytestmark = pytest.mark.usefixtures("backend")

SYSTEM = "systems/synthant.yaml"
# the whole ant with the contextual layer; a near feeder makes each run a few hundred ticks,
# and every run of seed 3 ends at the feeder (ticks 1697 and 1928)
SETS = ["episodes.first_timeout=3000", "episodes.timeout=1500",
        "processes.arena.module.params.arena.feeder_distance=1.0", "episodes.count=2"]
SEED = 3


def _leg(root: Path, out: Path, sets: list[str], ticks: int | None = None,
         checkpoint: Path | None = None, restore: Path | None = None) -> Simulator:
    return run(load(root / SYSTEM, SETS + sets, seed=SEED), out, ticks=ticks,
               checkpoint=checkpoint, restore=restore)


def _rows(f: h5py.File) -> dict[str, np.ndarray]:
    """Every dataset of the trace's groups and modules, by path."""
    out: dict[str, np.ndarray] = {}
    for top in ("groups", "modules"):
        f[top].visititems(lambda name, obj, top=top: out.__setitem__(f"{top}/{name}", obj[()])
                          if isinstance(obj, h5py.Dataset) else None)
    return out


@pytest.fixture(scope="module")
def unbroken(request, tmp_path_factory):
    """The unbroken run per backend: (trace path, final simulator)."""
    root = request.config.rootpath
    done: dict[str, tuple[Path, Simulator]] = {}

    def get(backend: str) -> tuple[Path, Simulator]:
        if backend not in done:
            out = tmp_path_factory.mktemp(f"unbroken_{backend}") / "full.h5"
            done[backend] = (out, _leg(root, out, []))
        return done[backend]

    return get


@pytest.mark.parametrize("stop", ["episode_end", "mid_episode"])
def test_restored_leg_continues_as_the_unbroken_run(root, tmp_path, backend, unbroken, stop):
    full_path, full = unbroken(backend)
    ckpt = tmp_path / "leg1.ckpt"
    if stop == "episode_end":  # as the experiments' legs: stop after the first run
        first = _leg(root, tmp_path / "leg1.h5", ["episodes.count=1"], checkpoint=ckpt)
    else:
        first = _leg(root, tmp_path / "leg1.h5", [], ticks=1800, checkpoint=ckpt)
    t0, k = first.tick, first.episode  # the restore point and the episodes closed before it
    assert (t0, k) == ((1698, 1) if stop == "episode_end" else (1800, 1))
    rest = _leg(root, tmp_path / "leg2.h5", [], restore=ckpt)

    assert rest.episodes == full.episodes
    np.testing.assert_array_equal(rest.built.pool, full.built.pool)
    np.testing.assert_array_equal(rest.built.rings, full.built.rings)
    with Trace(full_path) as a, Trace(tmp_path / "leg2.h5") as b:
        assert b.episodes == a.episodes[k:]
        # the first run's feeder arrival stored its sequence; the restored run stores only
        # its own, at its feeder arrival (no bogus one at the restored run's first tick)
        assert [e for e in b.events() if e["tick"] >= t0] == b.events()
        assert b.events() == [e for e in a.events() if e["tick"] >= t0]
        assert [e["tick"] for e in b.events("sequence")] == [1928]
        sel = a.ticks >= t0
        np.testing.assert_array_equal(b.ticks, a.ticks[sel])
    with h5py.File(full_path) as fa, h5py.File(tmp_path / "leg2.h5") as fb:
        ra, rb = _rows(fa), _rows(fb)
    assert set(rb) == set(ra)
    for name, got in rb.items():
        # per-tick rows from the restore point on, per-episode rows from the restored episode
        want = ra[name][sel] if len(ra[name]) == len(sel) else ra[name][k:]
        np.testing.assert_array_equal(got, want, err_msg=name)
