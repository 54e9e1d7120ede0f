import os
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")
# tests import the installed packages (`pip install -e .`): a packaging error fails here too
ROOT = Path(__file__).resolve().parents[1]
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
