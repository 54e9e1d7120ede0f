"""The golden SyntheticAnt trace: what it holds, how it is made, and how two of them differ.

``tests/synthant/test_golden.py`` runs the recipe below and compares the result with the
checked-in ``tests/data/golden_synthant.npz``. Any change of the model's behaviour (an
equation, a default, the tick order, a random stream) shows there as a difference, and
updating the file is then a deliberate step::

    .venv/bin/python tools/update_golden.py           # rewrite tests/data/golden_synthant.npz
    .venv/bin/python tools/update_golden.py -o x.npz  # write elsewhere, e.g. to compare

Commit the new file with the change that caused it, and say in the commit message why the
trace changed. Generate it from a checkout whose code is all committed (e.g. ``git archive
HEAD`` unpacked elsewhere and run there with ``PYTHONPATH=.:models``, so that its own code is
imported rather than the installed tree's): the file must reproduce the commit it lands in,
not a working tree with someone's unfinished change.

The recipe: experiment (a), ``systems/experiments/landmark_stability.yaml`` (the whole ant with
the contextual layer), cut to three runs with the feeder 1.2 m from the nest, seed 2, and the
landmarks displaced from run 2 on: run 1 explores with an empty memory; runs 2 and 3 are
guided by the stored vector and the memory; in run 2 a landmark found missing starts a
search, which the feeder's odour ends after 2.5 s, and in run 3 another is found missing.
``tests/synthant/test_golden.py`` checks that the file still covers memory guidance and a
search, and ``tests/test_export_nwb.py`` exports this trace; if a change of behaviour loses
them, pick another seed here.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from neurosim.cli import main as neurosim_main
from neurosim.trace import Trace

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "golden_synthant.npz"
SYSTEM = "systems/experiments/landmark_stability.yaml"
OVERRIDES = (
    "seed=2",
    "episodes.count=3",
    "episodes.first_timeout=9000",
    "episodes.timeout=4000",
    "processes.arena.module.params.arena.feeder_distance=1.2",
    "processes.arena.module.params.manipulations.0.from_run=2",
)
# float32 group states and float64 module states of one machine agree bit for bit; the
# tolerance only absorbs last-digit differences of another libm or BLAS
RTOL, ATOL = 1e-6, 1e-9
# events: floats in the payloads are compared after rounding to this many digits
PAYLOAD_DIGITS = 6


def _rounded(value: Any) -> Any:
    """``value`` (decoded JSON) with every float rounded to :data:`PAYLOAD_DIGITS` digits."""
    if isinstance(value, float):
        return round(value, PAYLOAD_DIGITS)
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    return value


def read(trace: Path) -> dict[str, np.ndarray]:
    """Everything the golden file keeps from a trace: groups, modules, episodes and events.

    Keys are ``groups/<name>/<state>``, ``modules/<module>/<key>``, ``episodes/<field>`` and
    ``events/<field>``; strings are numpy unicode arrays, so the file loads without pickle.
    """
    out: dict[str, np.ndarray] = {}
    with Trace(trace) as tr:
        out["ticks"] = tr.ticks
        for name, states in sorted(tr.groups.items()):
            for state in sorted(states):
                out[f"groups/{name}/{state}"] = tr.group(name, state)
        for module in sorted(tr.modules):
            for key in sorted(tr.modules[module]):
                out[f"modules/{module}/{key}"] = tr.module(module, key)
        eps = tr.episodes
        out["episodes/start_tick"] = np.array([e["start_tick"] for e in eps], dtype=np.int64)
        out["episodes/end_tick"] = np.array([e["end_tick"] for e in eps], dtype=np.int64)
        out["episodes/outcome"] = np.array([str(e["outcome"]) for e in eps])
        events = tr.events()
        out["events/tick"] = np.array([e["tick"] for e in events], dtype=np.int64)
        out["events/episode"] = np.array([e["episode"] for e in events], dtype=np.int64)
        out["events/kind"] = np.array([e["kind"] for e in events])
        out["events/payload"] = np.array(
            [json.dumps(_rounded(e["payload"]), sort_keys=True) for e in events]
        )
    return out


def run_recipe(workdir: Path) -> Path:
    """Run the recipe in ``workdir`` and return its trace (``golden.h5``)."""
    trace = workdir / "golden.h5"
    sets = [arg for value in OVERRIDES for arg in ("--set", value)]
    code = neurosim_main(["run", str(ROOT / SYSTEM), "-o", str(trace), "--quiet", *sets])
    if code != 0:
        raise RuntimeError(f"neurosim run {SYSTEM} exited with {code}")
    return trace


def collect(workdir: Path) -> dict[str, np.ndarray]:
    """Run the recipe in ``workdir`` and return what :func:`read` keeps of its trace."""
    return read(run_recipe(workdir))


def differences(got: dict[str, np.ndarray], want: dict[str, np.ndarray]) -> list[str]:
    """One line per array that differs between two golden dictionaries (empty if none).

    Numbers are compared with :data:`RTOL` and :data:`ATOL` (NaN equals NaN); for arrays with
    a time axis the line names the first differing row.
    """
    lines = [f"{k}: only in the golden file" for k in sorted(want.keys() - got.keys())]
    lines += [f"{k}: not in the golden file" for k in sorted(got.keys() - want.keys())]
    for k in sorted(got.keys() & want.keys()):
        a, b = got[k], want[k]
        if a.shape != b.shape:
            lines.append(f"{k}: shape {a.shape}, golden {b.shape}")
            continue
        if a.dtype.kind in "iufb" and b.dtype.kind in "iufb":
            same = np.isclose(a, b, rtol=RTOL, atol=ATOL, equal_nan=True)
        else:
            same = a == b
        if not same.all():
            rows = np.nonzero(~same.reshape(len(a), -1).all(axis=1))[0] if a.ndim else [0]
            first = int(rows[0])
            lines.append(
                f"{k}: {len(rows)} of {len(a) if a.ndim else 1} rows differ, first row {first}: "
                f"{(a[first] if a.ndim else a).tolist()} "
                f"(golden {(b[first] if b.ndim else b).tolist()})"
            )
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("-o", "--output", type=Path, default=GOLDEN, help="the .npz to write")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        data = collect(Path(tmp))
    args.output.parent.mkdir(parents=True, exist_ok=True)
    if args.output.exists():
        with np.load(args.output) as old:
            changed = differences(data, dict(old))
        print("\n".join(changed) if changed else "no change")
    np.savez_compressed(args.output, **data)
    size = args.output.stat().st_size
    print(f"wrote {args.output} ({len(data['ticks'])} ticks, {size / 1024:.0f} KiB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
