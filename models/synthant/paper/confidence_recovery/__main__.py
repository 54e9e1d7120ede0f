"""``python -m synthant.paper.confidence_recovery``: run seeds, write criteria and Fig. 7."""

from __future__ import annotations

import json
from pathlib import Path

from .acceptance import criteria
from .plotting import figures
from .protocol import run_seed


def main(argv: list[str] | None = None) -> int:
    """``python -m synthant.paper.confidence_recovery SEED ... -o DIR [--quick] [--set K=V]``."""
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds", type=int, nargs="+")
    ap.add_argument("-o", "--outdir", required=True)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="extra override for every leg (a model variant)")
    a = ap.parse_args(argv)
    out = Path(a.outdir)
    per_seed = []
    for s in a.seeds:
        r = run_seed(s, out, quick=a.quick, overrides=a.overrides)
        (out / f"confidence_recovery_s{s}" / "result.json").write_text(json.dumps(r))
        per_seed.append(r)
        print(f"seed {s}: {r['wall_s']:.1f} s", flush=True)
    crit = criteria(per_seed)
    (out / "criteria.json").write_text(json.dumps(crit, indent=1))
    figures(per_seed, out)
    print(json.dumps(crit, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
