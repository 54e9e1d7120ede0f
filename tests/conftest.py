import importlib.util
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


@pytest.fixture(params=["numpy", "compiled"])
def backend(request, monkeypatch) -> str:
    """Run the test once per backend: builds without an explicit backend use this one.

    Engine test modules request it for every test (``pytestmark = pytest.mark.usefixtures(
    "backend")``); the environment variable also reaches the CLI's subprocesses.
    """
    if request.param == "compiled":
        pytest.importorskip("numba")
    monkeypatch.setenv("NEUROSIM_BACKEND", request.param)
    return request.param


@pytest.fixture(scope="session")
def golden_tool(request):
    """``tools/update_golden.py`` as a module: the golden recipe (``run_recipe``, ``collect``)."""
    path = request.config.rootpath / "tools" / "update_golden.py"
    spec = importlib.util.spec_from_file_location("update_golden", path)
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    return tool
