"""Make ``models/`` importable so ``import synthant`` works before the package is installed."""

import sys
from pathlib import Path

MODELS = Path(__file__).resolve().parents[2] / "models"
if str(MODELS) not in sys.path:
    sys.path.insert(0, str(MODELS))
