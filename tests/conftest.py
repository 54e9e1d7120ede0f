import os
import sys
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "models"))  # `synthant` importable even without an install
os.environ.setdefault("PYTHONHASHSEED", "0")


@pytest.fixture
def root() -> Path:
    return ROOT


@pytest.fixture
def write(tmp_path):
    """Write a YAML file in tmp_path and return its path."""

    def _write(text: str, name: str = "system.yaml") -> Path:
        p = tmp_path / name
        p.write_text(text)
        return p

    return _write
