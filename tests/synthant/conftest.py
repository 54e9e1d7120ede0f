"""Make ``models/`` importable so ``import synthant`` works before the package is installed."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
for path in (ROOT / "models", ROOT):
    if str(path) not in sys.path:
        sys.path.insert(0, str(path))
