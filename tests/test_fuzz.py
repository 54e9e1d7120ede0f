"""Fuzzing the system files and ``import-iqr`` through the real command line.

Every case is a mutated shipped system (tests/fuzz_spec.py) or a mutated real ``.iqr`` file
(tests/fuzz_iqr.py) that runs through ``neurosim.cli.main`` in a worker process with a time
limit (tests/fuzz_run.py). Every outcome must be exit 0, or exit 2 with a message that names the
file and the line (or key), never a traceback, a crash or a hang. ``make test`` runs a fixed,
derandomized budget; ``make fuzz`` a long one (``NEUROSIM_FUZZ_EXAMPLES`` cases per test).

The plain tests at the end are the findings of this fuzzer, one case each, so that a fix that
regresses fails here without the fuzzer having to find it again.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .fuzz_iqr import SECRET, iqr_case
from .fuzz_run import Worker, check
from .fuzz_spec import spec_case

#: cases per fuzz test; make test: the default, make fuzz: thousands
EXAMPLES = int(os.environ.get("NEUROSIM_FUZZ_EXAMPLES", "0")) or None
FUZZ = settings(derandomize=True, deadline=None, database=None, print_blob=False,
                suppress_health_check=list(HealthCheck))


@pytest.fixture(scope="module")
def worker() -> Iterator[Worker]:
    w = Worker()
    yield w
    w.close()


def _report(worker: Worker, what: str) -> None:
    print(f"\nfuzz: {worker.cases} {what} cases tried")


def test_fuzz_system_files(worker: Worker, tmp_path: Path) -> None:
    """Mutated shipped systems: ``validate``, and ``run --ticks 5`` for a quarter of the valid."""
    worker.cases = 0

    @settings(FUZZ, max_examples=EXAMPLES or 120)
    @given(st.data())
    def case(data: st.DataObject) -> None:
        with tempfile.TemporaryDirectory(dir=tmp_path) as d:
            where = Path(d)
            entry, files, sets = spec_case(data.draw, where)
            out = check(worker, ["validate", str(entry), *sets], files, where)
            if out.rc == 0 and data.draw(st.integers(0, 3)) == 0:
                check(worker, ["run", str(entry), *sets, "--ticks", "5", "-q", "-o", "t.h5"],
                      files, where, run=True)

    case()
    _report(worker, "system file")


def test_fuzz_import_iqr(worker: Worker, tmp_path: Path) -> None:
    """Mutated real ``.iqr`` files and XML entity tricks through ``import-iqr``."""
    worker.cases = 0

    @settings(FUZZ, max_examples=EXAMPLES or 150)
    @given(st.data())
    def case(data: st.DataObject) -> None:
        with tempfile.TemporaryDirectory(dir=tmp_path) as d:
            where = Path(d)
            path = iqr_case(data.draw, where)
            out = check(worker, ["import-iqr", path.name, "-o", "out.yaml"], [path], where)
            written = where / "out.yaml"
            text = out.stdout + out.stderr + (written.read_text() if written.exists() else "")
            assert SECRET not in text, f"a local file leaked into the output\n{out.show()}"
            # the importer's own check of what it wrote: a warning, but never unreadable YAML
            assert "YAML syntax" not in out.stderr, out.show()

    case()
    _report(worker, "IQR file")


# -- the fuzzer's findings, one plain case each ---------------------------------------------

_RING = """neurosim: 1
name: ring
processes:
  p:
    groups:
      a: {shape: [2, 1], neuron: {type: linear_threshold}}
"""


def _validate(path: Path, capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    from neurosim.cli import main

    rc = main(["validate", str(path)])
    return rc, capsys.readouterr().err


@pytest.mark.parametrize("value, line", [
    ("!!binary aGVsbG8=", 2),  # bytes
    ("!!timestamp 2001-12-14", 2),  # a date
])
def test_tags_for_other_than_plain_data_are_refused_at_their_line(write, capsys, value, line):
    # were exit 1: "Object of type bytes is not JSON serializable"
    path = write(_RING.replace("name: ring", f"name: {value}"))
    rc, err = _validate(path, capsys)
    assert rc == 2 and err.startswith(f"{path}:{line}:7: error: name: tag ")
    assert "not allowed" in err


def test_a_date_is_text_as_in_yaml_1_2(write, capsys):
    # a plain 2001-12-14 was a datetime.date (YAML 1.1), then exit 1 from the JSON encoder
    from neurosim.spec import load

    assert load(write(_RING.replace("name: ring", "name: 2001-12-14"))).name == "2001-12-14"


def test_a_control_character_is_located(write, capsys):
    # the Python reader's ReaderError escaped the loader: exit 1
    path = write(_RING.replace("name: ring", "name: ri\x1cng"))
    rc, err = _validate(path, capsys)
    assert rc == 2 and err.startswith(f"{path}:2:9: error: YAML syntax: unacceptable character "
                                      "#x001c")


@pytest.mark.parametrize("text, line", [
    ("neurosim: 1\nname: x\nprocesses: [1, 2]\n", 3),
    ("neurosim: 1\nname: x\nprocesses: 3\n", 3),
    ("neurosim: 1\nname: x\nprocesses:\n  p:\n    groups: [a, b]\n", 5),
    (_RING + "connections: 3\n", 7),
])
def test_containers_of_the_wrong_type_are_located(write, capsys, text, line):
    # the shorthand expansion called .values() on them or iterated them: exit 1
    path = write(text)
    rc, err = _validate(path, capsys)
    assert rc == 2 and err.startswith(f"{path}:{line}:"), err


@pytest.mark.parametrize("value", ["inf", "-Infinity", "1e400"])
def test_an_infinite_iqr_size_is_a_note(tmp_path, capsys, value):
    # int(round(float("inf"))) raised OverflowError: exit 1
    from neurosim.cli import main

    src = (Path(__file__).parent / "iqr" / "topologies.iqr").read_text()
    assert src.count('hcount="4"') == 1
    path = tmp_path / "t.iqr"
    path.write_text(src.replace('hcount="4"', f'hcount="{value}"'))
    assert main(["import-iqr", str(path), "-o", str(tmp_path / "t.yaml")]) == 0
    assert f"hcount='{value}' is not a size >= 1; 1 is used" in (tmp_path / "t.yaml").read_text()


@pytest.mark.timeout(60)
def test_a_billion_laughs_in_iqr_text_is_refused_at_once(tmp_path, capsys):
    # the reader added each piece of text to a string: the expansion ran for minutes (quadratic)
    # before expat's amplification limit stopped it; now it stops in about a second
    from neurosim.cli import main

    src = (Path(__file__).parent / "iqr" / "topologies.iqr").read_text()
    lols = '<!ENTITY lol0 "lol">' + "".join(
        f'<!ENTITY lol{i} "{f"&lol{i - 1};" * 10}">' for i in range(1, 10))
    path = tmp_path / "laughs.iqr"
    path.write_text(f'<?xml version="1.0"?>\n<!DOCTYPE System [{lols}]>\n'
                    + src[src.index("<System"):].replace(">", ">&lol9;", 1))
    assert main(["import-iqr", str(path), "-o", str(tmp_path / "t.yaml")]) == 2
    assert capsys.readouterr().err.startswith(f"{path}:3:")


@pytest.mark.parametrize("override, message", [
    ("record.groups.a=[act, act]", "record.groups.a: 'act' is listed twice"),
    ("seed=18446744073709551616", "seed: Input should be less than 18446744073709551616"),
])
def test_what_the_trace_cannot_hold_is_refused_before_the_run(write, tmp_path, capsys,
                                                              override, message):
    # were exit 1 from the recorder ("recorded twice") or from HDF5 (a seed of 2**64)
    from neurosim.cli import main

    rc = main(["run", str(write(_RING)), "--ticks", "2", "-q", "-o", str(tmp_path / "t.h5"),
               "--set", override])
    assert rc == 2 and message in capsys.readouterr().err


def test_a_lone_surrogate_is_refused_at_its_line(write, capsys):
    # "\ud800" reached pydantic's JSON parser: "Invalid JSON: unexpected end of hex escape"
    # at line 1, column 1
    path = write(_RING.replace("name: ring", 'name: "a\\ud800"'))
    rc, err = _validate(path, capsys)
    assert rc == 2 and err.startswith(f"{path}:2:7: error: a lone surrogate"), err


def test_thousands_of_errors_are_reported_in_linear_time(write, capsys):
    # one message per key was chosen by comparing every pair of keys: 2,000 broken
    # connections took 30 s of CPU (CPU time, so that a busy machine does not fail this)
    import time

    text = _RING + "connections: [" + ", ".join(["{type: fixed}"] * 3000) + "]\n"
    path = write(text)
    _validate(write(_RING, "warm.yaml"), capsys)
    t = time.process_time()
    rc, err = _validate(path, capsys)
    assert rc == 2 and err.count("\n") >= 3000
    assert time.process_time() - t < 8


@pytest.mark.parametrize("value, message", [
    ("!!timestamp x", "'x' is not a valid timestamp"),  # was AttributeError: exit 1
    ("!!bool x", "'x' is not a valid bool"),  # was KeyError: exit 1
    ("!!int abc", "'abc' is not a valid int"),  # was "integer of 3 characters; at most ..."
])
def test_an_explicit_tag_on_a_value_it_does_not_fit_is_located(write, capsys, value, message):
    path = write(_RING.replace("name: ring", f"name: {value}"))
    rc, err = _validate(path, capsys)
    assert rc == 2 and err.startswith(f"{path}:2:7: error: {message}"), err


def test_an_iqr_file_of_a_thousand_processes_converts_in_linear_time(tmp_path):
    # the YAML writer scanned every comment for every value: quadratic, minutes for a real file
    # whose process was repeated 1000 times (CPU time: a busy machine does not fail this)
    import copy
    import time
    import xml.etree.ElementTree as ET

    from neurosim.iqr import convert

    root = ET.parse(Path(__file__).parent / "iqr" / "topologies.iqr").getroot()
    proc = root.find("Process")
    assert proc is not None
    root.extend(copy.deepcopy(proc) for _ in range(1000))
    path = tmp_path / "many.iqr"
    path.write_text(ET.tostring(root, encoding="unicode"))
    t = time.process_time()
    text = convert(path)
    assert time.process_time() - t < 4
    assert "\n  layers:" in text and "\n  layers_1001:" in text  # every process
