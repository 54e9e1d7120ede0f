"""The spec layer: safe YAML, includes, overrides, validation messages, dump round trip."""

import re
from pathlib import Path

import pytest
import yaml

import neurosim
from neurosim.cli import main
from neurosim.errors import ConfigError

BAD = sorted((Path(__file__).parent / "bad").glob("*.yaml"))


def _expect(path: Path):
    first = path.read_bytes().split(b"\n", 1)[0].decode("utf-8", "replace")
    m = re.match(r"# expect: (\d+):(\d+) (.*)", first)
    if m:
        return int(m.group(1)), int(m.group(2)), m.group(3)
    return None


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_input_exits_2_with_location(path, capsys):
    code = main(["validate", str(path)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    assert err.count("\n") >= 1 and err.startswith(str(path)), err
    exp = _expect(path)
    if exp:
        line, col, pattern = exp
        assert err.startswith(f"{path}:{line}:{col}: error: "), err
        assert re.search(pattern, err), err
    else:  # empty and binary files: line 1
        assert err.startswith(f"{path}:1:1: error: "), err


def test_python_tag_never_executes(tmp_path):
    marker = Path("/tmp/neurosim_pwned")
    marker.unlink(missing_ok=True)
    main(["validate", str(Path(__file__).parent / "bad" / "python_tag.yaml")])
    assert not marker.exists()


def test_several_errors_reported_at_once(write):
    p = write("neurosim: 1\nseed: -1\nprocesses:\n  p:\n    groups:\n      a: {shape: 0}\n")
    with pytest.raises(ConfigError) as e:
        neurosim.load(p)
    text = str(e.value)
    assert f"{p}:2:7" in text and f"{p}:6:18" in text


def test_include_relative_and_merge(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "layer.yaml").write_text(
        "processes:\n  p:\n    groups:\n      a: {shape: 3}\n"
        "connections:\n  - {source: a, target: a, name: self}\n")
    (tmp_path / "main.yaml").write_text(
        "neurosim: 1\ninclude: [sub/layer.yaml]\nprocesses:\n  p:\n    groups:\n"
        "      b: {shape: 2}\nconnections:\n  - {source: b, target: a}\n")
    spec = neurosim.load(tmp_path / "main.yaml")
    assert set(spec.groups()) == {"a", "b"}
    assert sorted(c.name for c in spec.connections) == ["b->a", "self"]


def test_error_in_included_file_names_that_file(tmp_path):
    (tmp_path / "layer.yaml").write_text("processes:\n  p:\n    groups:\n      a: {shap: 3}\n")
    (tmp_path / "main.yaml").write_text("neurosim: 1\ninclude: [layer.yaml]\n")
    with pytest.raises(ConfigError) as e:
        neurosim.load(tmp_path / "main.yaml")
    assert str(e.value).startswith(f"{tmp_path / 'layer.yaml'}:4:11")


def test_overrides(write):
    p = write("neurosim: 1\nseed: 1\nprocesses:\n  p:\n    groups:\n      a: {shape: 3}\n"
              "      b: {shape: 3}\nconnections:\n  - {name: ab, source: a, target: b}\n")
    spec = neurosim.load(p, ["seed=7", "connections.ab.synapse.weight=0.25",
                             "processes.p.groups.a.neuron.type=sigmoid", "dt=1e-3"])
    assert spec.seed == 7 and spec.dt == 1e-3
    assert spec.connections[0].component("synapse").params.weight == 0.25
    assert spec.groups()["a"].neuron_type.type == "sigmoid"


def test_override_errors_name_the_command_line(write):
    p = write("neurosim: 1\nprocesses:\n  p:\n    groups:\n      a: {shape: 3}\n")
    with pytest.raises(ConfigError) as e:
        neurosim.load(p, ["processes.p.groups.a.shpe=3"])
    assert "<command line> --set processes.p.groups.a.shpe=3" in str(e.value)
    assert "did you mean 'shape'" in str(e.value)
    with pytest.raises(ConfigError):
        neurosim.load(p, ["connections.nope.weight=1"])
    with pytest.raises(ConfigError):
        neurosim.load(p, ["novalue"])


def test_yaml12_scalars(write):
    p = write("neurosim: 1\nname: off\ndt: 1e-3\n")
    spec = neurosim.load(p)
    assert spec.name == "off" and spec.dt == 1e-3


@pytest.mark.parametrize("name", ["wta_ring", "hebbian_association", "delay_line"])
def test_dump_round_trip(root, name, tmp_path):
    spec = neurosim.load(root / "systems" / "examples" / f"{name}.yaml")
    text = neurosim.dump(spec)
    again = neurosim.loads(text)
    assert neurosim.dump(again) == text
    assert again.model_dump() == spec.model_dump()


SYSTEM_FILES = sorted((Path(__file__).parents[1] / "systems").rglob("*.yaml"))
BAD_FILES = sorted((Path(__file__).parent / "bad").glob("*.yaml"))


@pytest.mark.parametrize("path", SYSTEM_FILES + BAD_FILES, ids=lambda p: p.name)
def test_the_c_parser_reads_what_the_python_parser_reads(path):
    # libyaml parses (several times faster); the Python parser is the reference
    from neurosim.spec import yamlio

    if yamlio._FastLoader is yamlio._Loader:
        pytest.skip("PyYAML without libyaml")
    try:
        text = yamlio.read_text(path)
    except ConfigError:
        return  # refused before parsing (binary, empty, tabs)

    def outcome(cls):
        try:
            return yamlio._parse(cls, text, str(path))
        except ConfigError as exc:
            return type(exc)
    fast, slow = outcome(yamlio._FastLoader), outcome(yamlio._Loader)
    assert fast == slow
    data = slow[0] if isinstance(slow, tuple) else None
    if isinstance(data, dict):
        assert yamlio.dump(data) == yaml.safe_dump(data, sort_keys=False,
                                                   default_flow_style=None, allow_unicode=True)
