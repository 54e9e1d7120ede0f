"""synthant.paper finds the experiments' system files in the installed package, or in the
repository tree it is imported from."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import synthant.systems
import yaml
from synthant.paper import legs

NAMES = ("landmark_stability", "confidence_recovery", "manipulation")


def _includes(path: Path) -> list[Path]:
    """Every file ``path`` includes, recursively (relative to the including file)."""
    out = []
    for inc in yaml.safe_load(path.read_text()).get("include", []):
        p = (path.parent / inc).resolve()
        out += [p, *_includes(p)]
    return out


@pytest.mark.parametrize("name", NAMES)
def test_experiment_files_ship_with_the_package(name):
    shipped = Path(synthant.systems.__file__).parent
    path = legs.experiment(name)
    assert path == shipped / "experiments" / f"{name}.yaml" and path.is_file()
    included = _includes(path)
    assert included and all(p.is_file() and p.is_relative_to(shipped) for p in included)



def test_a_copy_of_the_tree_runs_its_own_system_files(request, tmp_path):
    # as a `git archive` export run with PYTHONPATH=.:models: its code and its systems/, not the
    # installed tree's (the editable install maps synthant.systems to the original checkout)
    root = request.config.rootpath
    shutil.copytree(root / "models" / "synthant", tmp_path / "models" / "synthant",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(root / "systems", tmp_path / "systems")
    code = "from synthant.paper.legs import experiment; print(experiment('manipulation'))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=tmp_path, env={"PYTHONPATH": str(tmp_path / "models")})
    assert Path(out.stdout.strip()) == tmp_path / "systems" / "experiments" / "manipulation.yaml"
