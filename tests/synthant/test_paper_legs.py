"""synthant.paper finds the experiments' system files in the installed package, not the tree."""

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

