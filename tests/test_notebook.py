"""docs/notebooks/synthant_tour.ipynb runs from top to bottom (so it never goes stale) and is
committed without its rendered output."""

import json

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
for extra in ("xarray", "pandas", "pynwb", "matplotlib", "ipykernel"):
    pytest.importorskip(extra)

NOTEBOOK = "docs/notebooks/synthant_tour.ipynb"


def test_the_notebook_is_committed_without_output(root):
    nb = json.loads((root / NOTEBOOK).read_text())
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert code
    assert all(c["outputs"] == [] and c["execution_count"] is None for c in code)


def test_the_notebook_executes(root, tmp_path, monkeypatch):
    monkeypatch.delenv("MPLBACKEND", raising=False)  # the kernel's inline backend draws PNGs
    monkeypatch.setenv("TMPDIR", str(tmp_path))  # the notebook's output folder goes here
    nb = nbformat.read(root / NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=240, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    images = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
              if "image/png" in o.get("data", {})]
    assert len(images) >= 3  # the trajectory, the decoding and the reliability figures
    assert list(tmp_path.glob("synthant_tour_*/tour.nwb"))  # the export ran, in TMPDIR
