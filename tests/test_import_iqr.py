"""`neurosim import-iqr`: IQR system files (.iqr) converted to neurosim YAML (iqr.md §1, §4, §7).

Expected connectivity is worked out by hand from docs/iqr.md §4 (projection points,
ceil/floor rectangle rule, distances to the real projection point, round-half-away delays,
gain = A_max − α) and compared with what the converted system builds.
"""

from __future__ import annotations

import argparse
import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import neurosim
from neurosim.build import build, export_connectivity
from neurosim.errors import ConfigError
from neurosim.iqr import add_parser, cmd_import, convert

pytestmark = pytest.mark.usefixtures("backend")  # every test on both backends

FIXTURES = Path(__file__).parent / "iqr"
# shared/ lies beside the repository (in CI too: a copy next to the clone)
EXAMPLES = Path(os.environ.get(
    "IQR_EXAMPLES", Path(__file__).resolve().parents[2] / "shared" / "iqr-examples"))
EXAMPLE_FILES = sorted(EXAMPLES.glob("*.iqr")) if EXAMPLES.is_dir() else []


def load(path):
    """Convert, validate and build; return (yaml text, spec, built, connectivity)."""
    text = convert(path)
    spec = neurosim.loads(text, str(path))
    built = build(spec)
    return text, spec, built, export_connectivity(built)


def data(text):
    return yaml.safe_load(text)


def synapses(conn, *fields):
    """The synapses of one exported connection as a sorted list of tuples."""
    cols = [conn[f] for f in ("pre", "post", *fields)]
    return sorted(tuple(float(c[i]) if c.dtype.kind == "f" else int(c[i]) for c in cols)
                  for i in range(len(conn["pre"])))


def header(text):
    return text.split("\nneurosim: 1")[0]


def write(tmp_path, body, name="x.iqr"):
    p = tmp_path / name
    p.write_text(body)
    return p


# --------------------------------------------------------------------------------------------
# the example files shipped with IQR
# --------------------------------------------------------------------------------------------


@pytest.mark.skipif(not EXAMPLE_FILES, reason=f"no IQR examples in {EXAMPLES}")
@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=lambda p: p.name)
def test_every_iqr_example_converts_validates_and_builds(path):
    text, spec, built, _ = load(path)
    assert text.startswith("# Imported by `neurosim import-iqr` from the IQR system file")
    assert str(path) in text.splitlines()[0]
    root = ET.parse(path).getroot()
    n_groups = len(root.findall("./Process/Group"))
    assert len(built.groups) == n_groups
    assert len(built.connections) == len(root.findall("./Connection"))
    # every example drives hardware or video: the module is commented out, not imported
    modules = root.findall("./Process/Module")
    assert all(p.module is None for p in spec.processes.values())
    for m in modules:
        assert f"module '{m.get('name')}'" in header(text)
        assert f"#   type: {m.get('name')}" in text
    cps = float(root.get("cylesPerSecond"))
    if cps > 0:
        assert spec.dt == pytest.approx(1 / cps)
        assert f"cylesPerSecond={root.get('cylesPerSecond')}" in text


@pytest.mark.skipif(not (EXAMPLES / "Lego.iqr").exists(), reason="no Lego.iqr")
def test_lego_example_maps_groups_connection_and_module_xrefs():
    text, spec, built, conn = load(EXAMPLES / "Lego.iqr")
    d = data(text)
    groups = d["processes"]["New_Process_1"]["groups"]
    assert list(groups) == ["const_input", "Motor", "float", "flip", "sensors"]
    assert groups["const_input"]["neuron"] == {"type": "random_spike", "probability": 1.0,
                                               "spike_amplitude": 0.1}
    assert groups["Motor"]["shape"] == [3, 2]
    assert groups["float"]["neuron"]["type"] == "integrate_fire"
    c = d["connections"][0]
    assert c["pattern"] == {"type": "mapped", "mode": "center", "source": "all",
                            "target": {"region": [1, 1, 3, 1]}}
    assert c["synapse"] == {"type": "fixed", "weight": 0.0}
    assert spec.dt == pytest.approx(0.05)
    module = commented_module(text)
    assert module["type"] == "moduleLegoMindStorm"
    assert module["params"]["DeviceName"] == "/udev/ttyUSB0"
    assert module["inputs"] == {"motorInput": "Motor", "floatInput": "float", "flipInput": "flip"}
    assert module["outputs"] == {"SensorOutput": "sensors"}
    # const input (3x1) mapped 1:1 onto the 3x1 region at the top of Motor (3x2)
    assert synapses(conn["Connection_const_input_to_Motor"]) == [(0, 0), (1, 1), (2, 2)]


@pytest.mark.skipif(not (EXAMPLES / "CommandBuild_test.iqr").exists(), reason="no example")
def test_commandbuild_example_user_types_and_missing_attenuation():
    text, spec, built, conn = load(EXAMPLES / "CommandBuild_test.iqr")
    assert "neuronLTShuntingInhib" in header(text) and "neuronIFadaptingTH" in header(text)
    assert all(g.neuron_type.type == "linear_threshold" for g in spec.groups().values())
    for c in conn.values():  # FunUniform delay 1000, no AttenuationFunction: gain 1
        assert list(c["delay"]) == [1000] and list(c["gain"]) == [1.0]
    assert len({c.name for c in spec.connections}) == 5  # "Copy of ..." names made unique


def commented_module(text):
    """The commented-out ``module:`` block, parsed as YAML."""
    lines = text.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.strip() == "# module:")
    indent = lines[start].index("#")
    block = [lines[start][indent + 2:]]
    for ln in lines[start + 1:]:
        if not ln.strip().startswith("#   "):
            break
        block.append(ln[indent + 2:])
    return yaml.safe_load("\n".join(block))["module"]


# --------------------------------------------------------------------------------------------
# hand-written fixtures: one per mapping
# --------------------------------------------------------------------------------------------


def test_mapped_center_rect_pf_linear_delay_matches_iqr_geometry():
    text, spec, built, conn = load(FIXTURES / "mapped_linear.iqr")
    # src 2x1 is smaller than tgt 4x1: r = 2, projection points X = (x - 1/2)·2 + 1/2 = 1.5, 3.5.
    # PF: pre = the source cell, ArbRect 3x1 in the target around X: x in [ceil(X - 1.5),
    # floor(X + 1.5)] = [0, 3] and [2, 5], out-of-group cells dropped; distance |x - X|.
    # FunLinear delay: 0 + 4·δ/δ_max with δ_max = 1.5, rounded half away: 0.5 → 1, 1.5 → 4.
    # FunUniform attenuation 0.25: gain = 1 − 0.25. Weight 0.5.
    expected = [(0, 0, 0.5, 1), (0, 1, 0.5, 1), (0, 2, 1.5, 4),
                (1, 1, 1.5, 4), (1, 2, 0.5, 1), (1, 3, 0.5, 1)]
    c = conn["src_layer_to_tgt"]
    assert synapses(c, "dist", "delay") == expected
    assert np.all(c["gain"] == 0.75) and np.all(c["weight"] == 0.5)
    assert spec.connections[0].kind == "inhibitory"
    d = data(text)
    assert d["connections"][0]["delay"] == {"type": "linear", "min": 0, "max": 4}
    assert d["connections"][0]["arborization"]["direction"] == "PF"
    assert spec.dt == pytest.approx(1 / 50)
    assert d["doc"] == "Hand-written fixture."
    assert "Everything in the file was carried over." in header(text)


def test_foreach_with_list_and_region():
    text, spec, built, conn = load(FIXTURES / "foreach_tuples.iqr")
    # source List (1,1), (3,2) in A (W=3) → cells 0, 5; (0,1) is dropped.
    # target Region x=2, y=1..2 in B (W=2) → cells 1, 3. Foreach: the Cartesian product.
    assert synapses(conn["foreach_list"], "delay") == [(0, 1, 2), (0, 3, 2), (5, 1, 2),
                                                       (5, 3, 2)]
    c = data(text)["connections"][0]
    assert c["pattern"] == {"type": "foreach", "source": {"points": [[1, 1], [3, 2]]},
                            "target": {"region": [2, 1, 1, 2]}}
    assert "(0, 1)" in header(text)


def test_unknown_connection_type_is_excitatory():
    text, spec, *_ = load(FIXTURES / "foreach_tuples.iqr")
    kinds = {c.name: c.kind for c in spec.connections}
    assert kinds == {"foreach_list": "excitatory", "tuples": "modulatory",
                     "mapped_all": "excitatory"}
    assert "connection type 'shunting'" in text


def test_tuples_concatenate_products_and_drop_empty_tuples():
    text, spec, built, conn = load(FIXTURES / "foreach_tuples.iqr")
    # tuple 1: (1,1), (2,1) × (2,2) → (0, 3), (1, 3); tuple 2: (3,1) × (1,1), (1,2) → (2, 0),
    # (2, 2); tuple 3 loses its only source point (0, 0) and is removed, as IQR does.
    c = conn["tuples"]
    assert list(zip(c["pre"].tolist(), c["post"].tolist(), strict=True)) == \
        [(0, 3), (1, 3), (2, 0), (2, 2)]
    pattern = data(text)["connections"][1]["pattern"]
    assert pattern == {"type": "tuples", "tuples": [
        {"source": [[1, 1], [2, 1]], "target": [[2, 2]]},
        {"source": [[3, 1]], "target": [[1, 1], [1, 2]]}]}


def test_mapped_all_region_and_ellipse_pf_map_one_to_one():
    text, *_ = load(FIXTURES / "foreach_tuples.iqr")
    c = data(text)["connections"][2]
    assert c["pattern"] == {"type": "mapped", "mode": "all",
                            "source": {"region": [1, 1, 2, 2]}, "target": "all"}
    assert c["arborization"] == {"type": "ellipse", "width": 2, "height": 2, "direction": "PF",
                                 "initialization_probability": 0.5}
    assert c["kind"] == "excitatory"  # no type attribute


def test_cylinder_wraps_and_missing_cylinder_attributes():
    text, spec, built, conn = load(FIXTURES / "topologies.iqr")
    groups = data(text)["processes"]["layers"]["groups"]
    assert groups["ring"]["topology"] == {"type": "rect", "wrap_x": True}  # cylinderVert
    assert groups["torus"]["topology"] == {"type": "rect", "wrap_x": True, "wrap_y": True}
    assert "topology" not in groups["plain"] and groups["plain"]["shape"] == [2, 2]
    # ring 4x1 onto itself, ArbRect 3x1 RF around each cell x: x−1, x, x+1 with distances
    # 1, 0, 1 measured unwrapped, then wrapped (x = 0 → 4, x = 5 → 1).
    expected = sorted((p % 4, q, abs(p - q) * 1.0) for q in range(4) for p in (q - 1, q, q + 1))
    assert synapses(conn["ring_lateral"], "dist") == expected


def test_sparse_topology_drops_nonpositive_and_duplicate_sites():
    text, spec, built, conn = load(FIXTURES / "topologies.iqr")
    g = data(text)["processes"]["layers"]["groups"]["sparse"]
    assert g["topology"] == {"type": "sparse", "points": [[2, 1], [1, 1], [3, 2]]}
    assert "shape" not in g
    assert built.groups["sparse"].size == 3
    assert "dropped, as IQR's parser does" in text
    assert "(2, 1) is listed twice" in header(text)
    c = conn["onto_sparse"]  # foreach all × all, 4 × 3
    assert len(c["pre"]) == 12 and sorted(set(c["post"].tolist())) == [0, 1, 2]


def test_hex_topology_becomes_a_rectangle_with_a_note():
    text, *_ = load(FIXTURES / "topologies.iqr")
    assert data(text)["processes"]["layers"]["groups"]["hex"]["shape"] == [2, 3]
    assert "TopologyHex" in header(text)


def test_hebbian_with_freedback_and_missing_attenuation():
    text, spec, built, conn = load(FIXTURES / "hebbian_functions.iqr")
    c = next(c for c in data(text)["connections"] if c["name"] == "hebb")
    assert c["synapse"] == {"type": "hebbian", "learning_rate": 0.05}  # no decay: IQR ignores it
    assert c["feedback"] == {"postact": "act"}
    assert c["attenuation"] == {"type": "uniform", "value": 0.0}
    assert "decay=0.1 is declared but ignored" in text
    hebb = conn["hebb"]
    assert np.all(hebb["weight"] == 0.0)  # IQR: every Hebbian weight starts at 0
    assert np.all(hebb["gain"] == 1.0)    # missing AttenuationFunction: FunUniform 0
    assert len(hebb["pre"]) == 4


def test_funrandom_reads_max_not_probability():
    text, spec, built, conn = load(FIXTURES / "hebbian_functions.iqr")
    c = next(c for c in data(text)["connections"] if c["name"] == "random_gain")
    assert c["attenuation"] == {"type": "random", "max": 0.5}
    assert c["delay"] == {"type": "random"}  # only probability="3": IQR reads max = 0
    g = conn["random_gain"]["gain"]
    assert np.all((g >= 0.5) & (g <= 1.0))  # A_max = 1, α ~ U[0, 0.5]
    assert np.allclose(np.round((1 - g) * 1e4), (1 - g) * 1e4)  # steps of 1e-4
    assert np.all(conn["random_gain"]["delay"] == 0)
    assert c["synapse"] == {"type": "fixed", "weight": 0.3}  # synapseUniformFixedWeight


def test_apical_shunt_functions_and_windows():
    text, spec, built, conn = load(FIXTURES / "hebbian_functions.iqr")
    cs = {c["name"]: c for c in data(text)["connections"]}
    assert cs["shunt"]["synapse"] == {"type": "apical_shunt"}
    assert cs["shunt"]["feedback"] == {"apical_shunt": "shunt"}  # apicalFeedback dropped
    assert cs["shunt"]["arborization"] == {
        "type": "rect_window", "inner_width": 0, "inner_height": 0, "outer_width": 3,
        "outer_height": 1, "direction": "RF", "initialization_probability": 1.0}
    assert cs["gauss"]["delay"] == {"type": "block", "min": 1, "max": 3, "width": 2}
    assert cs["gauss"]["attenuation"] == {"type": "gaussian", "min": 0.0, "max": 1.0,
                                          "sigma": 0.5}
    assert cs["gauss"]["arborization"]["type"] == "ellipse_window"
    assert cs["random_arbor"]["arborization"] == {"type": "random", "count": 2,
                                                  "direction": "RF",
                                                  "initialization_probability": 1.0}
    assert cs["all_arbor"]["arborization"]["type"] == "all"
    assert cs["all_arbor"]["synapse"] == {"type": "fixed", "weight": 1.0}  # no <Synapse>
    assert cs["all_arbor"]["kind"] == "inhibitory"
    # foreach 3 × 2 pairs; ArbAll RF puts every source cell (3) on each pair
    assert len(conn["all_arbor"]["pre"]) == 3 * 2 * 3


def test_neuron_types_and_parameter_names():
    text, spec, *_ = load(FIXTURES / "hebbian_functions.iqr")
    groups = data(text)["processes"]["net"]["groups"]
    assert groups["post"]["neuron"] == {"type": "integrate_fire", "exc_gain": 2.0,
                                        "persistence": 0.5, "clip": True, "threshold": 0.3,
                                        "spike_amplitude": 0.5, "reset": 0.2}
    assert groups["pyr"]["neuron"] == {"type": "pyramidal_apical_shunt", "persistence": 0.5,
                                       "threshold": 0.2, "reset": 1.0}
    assert groups["sig"]["neuron"] == {"type": "sigmoid", "midpoint": 0.5, "slope": 0.8}
    assert groups["noise"]["neuron"] == {"type": "random_spike", "probability": 0.3,
                                         "spike_amplitude": 0.7}
    assert groups["pre"]["neuron"] == {"type": "linear_threshold"}
    assert spec.dt == pytest.approx(0.04)


def test_unknown_neuron_and_synapse_types_are_kept_with_warnings():
    text, spec, built, conn = load(FIXTURES / "unknown_types.iqr")
    d = data(text)
    g = d["processes"]["robot"]["groups"]["my_group"]
    assert g["neuron"] == {"type": "linear_threshold", "exc_gain": 0.5, "inh_gain": 1.0}
    assert "WARNING: IQR neuron type 'neuronLTShuntingInhib'" in text
    assert "inhThreshold=0.7" in header(text)
    assert "consider type integrate_fire" in text  # neuronIFadaptingTH has spkAmpl
    stdp = next(c for c in d["connections"] if c["name"] == "stdp")
    assert stdp["synapse"] == {"type": "fixed", "weight": 0.7}
    assert "WARNING: IQR synapse type 'synapseSTDP'" in header(text)
    assert "tau=20" in header(text)


def test_out_of_range_values_are_clamped_or_kept():
    text, spec, built, conn = load(FIXTURES / "unknown_types.iqr")
    d = data(text)
    n = d["processes"]["robot"]["groups"]["my_group_2"]["neuron"]
    assert n["exc_gain"] == 0.0        # -2: gains must be >= 0
    assert n["persistence"] == 1.0     # 1.5: persistence in [0, 1]
    assert n["threshold"] == 2.0       # outside IQR's GUI range [0, 1] but valid: kept
    assert "probability" not in n      # 'abc': default
    assert n["vm_min"] == n["vm_max"] == 0.2  # vmMin > vmMax with clipVm: IQR clips to vmMax
    stdp = next(c for c in d["connections"] if c["name"] == "stdp")
    assert stdp["arborization"]["width"] == 1 and \
        stdp["arborization"]["initialization_probability"] == 1.0
    assert stdp["delay"] == {"type": "uniform", "value": 1000}
    assert stdp["attenuation"] == {"type": "uniform", "value": 1.0}
    strong = next(c for c in d["connections"] if c["name"] == "strong")
    assert strong["synapse"]["weight"] == 2.0  # IQR's [-1, 1] is a GUI range only
    assert strong["attenuation"] == {"type": "uniform", "value": 0.0}  # FunKernel
    for what in ("excGain=-2", "vmPrs=1.5", "FunUniform@value=1500", "ArbRect@width=0",
                 "FunKernel"):
        assert what in header(text)


def test_hardware_module_becomes_a_comment_block():
    text, spec, built, conn = load(FIXTURES / "unknown_types.iqr")
    assert all(p.module is None for p in spec.processes.values())
    assert "module 'moduleKhepera' (disabled in IQR)" in header(text)
    module = commented_module(text)
    assert module == {"type": "moduleKhepera",
                      "params": {"SpeedMax": 255, "SerialPort": "/dev/ttyS0",
                                 "ShowOutput": True},
                      "inputs": {"motorInput": "my_group"},
                      "outputs": {"proximalOutput": "my_group_2",
                                  "ambientOutput": "<no group no-such-group>"}}


def test_names_are_unique_and_yaml_safe():
    text, spec, built, conn = load(FIXTURES / "unknown_types.iqr")
    assert list(spec.processes) == ["robot", "robot_2"]
    assert sorted(spec.groups()) == ["group_1st", "group_true", "my_group", "my_group_2"]
    assert spec.name == "unknown: types & modules"
    assert spec.dt == neurosim.loads("neurosim: 1").dt  # cylesPerSecond 0: no dt
    assert "cylesPerSecond=0" in text
    # the connection whose only List point is invalid is left out, and says so
    assert [c.name for c in spec.connections] == ["stdp", "strong"]
    assert "'empty_list'" in header(text) and "left out" in header(text)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
# XML normalises "\r" in attribute values to "\n" (XML 1.0 §2.11), so names never hold it
@given(st.lists(st.text(st.characters(blacklist_characters="\r"), min_size=0, max_size=12),
                min_size=1, max_size=5))
def test_any_group_and_connection_names_give_valid_yaml(names):
    names = [re.sub(r"[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]", "", n)
             for n in names]
    system = ET.Element("System", name=names[0], cylesPerSecond="30")
    proc = ET.SubElement(system, "Process", name=names[-1], id="p")
    for i, n in enumerate(names):
        g = ET.SubElement(proc, "Group", name=n, id=f"g{i}")
        ET.SubElement(ET.SubElement(g, "Topology"), "TopologyRect", hcount="1", vcount="1")
        ET.SubElement(g, "Neuron", name="neuronLinearThreshold")
        ET.SubElement(g, "Note").text = n
        c = ET.SubElement(system, "Connection", name=n, source=f"g{i}", target="g0")
        ET.SubElement(ET.SubElement(c, "Pattern"), "PatternForeach").extend(
            [ET.Element("All"), ET.Element("All")])
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "names.iqr"
        ET.ElementTree(system).write(p, encoding="utf-8", xml_declaration=True)
        text = convert(p)
    spec = neurosim.loads(text)
    assert len(spec.groups()) == len(names) and len(spec.connections) == len(names)
    assert spec.name == (names[0] or "names")
    assert [g.doc for g in spec.groups().values()] == [n.strip() for n in names]
    for name in [*spec.groups(), *(c.name for c in spec.connections)]:
        assert re.fullmatch(r"[A-Za-z_][A-Za-z0-9_\-]*", name)


# --------------------------------------------------------------------------------------------
# bad inputs
# --------------------------------------------------------------------------------------------


SYSTEM = """<?xml version="1.0"?>
<System name="s" cylesPerSecond="0" id="s">
  <Process name="p" id="p">
    <Group name="a" id="ga">
      <Topology><TopologyRect hcount="1" vcount="1"/></Topology>
      <Neuron name="neuronLinearThreshold"/>
    </Group>
  </Process>
  {connection}
</System>
"""


def test_not_xml_is_a_config_error_with_line(tmp_path):
    with pytest.raises(ConfigError, match=r"x\.iqr:1:\d+: error: not an IQR system file: XML"):
        convert(write(tmp_path, "this is not XML"))


def test_broken_xml_reports_the_line(tmp_path):
    with pytest.raises(ConfigError, match=r"x\.iqr:3:\d+: .*mismatched tag"):
        convert(write(tmp_path, "<System>\n  <Process>\n</System>\n"))


def test_empty_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="not an IQR system file"):
        convert(write(tmp_path, ""))


@pytest.mark.parametrize("root, hint", [("Foo", "expected <System>"),
                                        ("AERExportSystem", "AER connectivity export")])
def test_wrong_root_element_is_a_config_error(tmp_path, root, hint):
    with pytest.raises(ConfigError, match=f"x.iqr:2:1: .*<{root}>.*{hint}"):
        convert(write(tmp_path, f'<?xml version="1.0"?>\n<{root} name="x"/>\n'))


def test_missing_group_reference_is_a_config_error_at_the_connection(tmp_path):
    conn = '<Connection name="c" id="c" source="ga" target="nope"></Connection>'
    with pytest.raises(ConfigError, match=r"x\.iqr:9:3: .*target 'nope' is not the id"):
        convert(write(tmp_path, SYSTEM.format(connection=conn)))
    conn = '<Connection name="c" id="c" target="ga"></Connection>'
    with pytest.raises(ConfigError, match="no 'source' attribute"):
        convert(write(tmp_path, SYSTEM.format(connection=conn)))


def test_missing_file_and_directory_are_config_errors(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        convert(tmp_path / "missing.iqr")
    with pytest.raises(ConfigError, match="is a directory"):
        convert(tmp_path)


def test_sparse_topology_without_valid_sites_is_a_config_error(tmp_path):
    body = SYSTEM.format(connection="").replace(
        '<TopologyRect hcount="1" vcount="1"/>',
        '<TopologySparse><Point x="0" y="1"/></TopologySparse>')
    with pytest.raises(ConfigError, match="group 'a': TopologySparse has no site"):
        convert(write(tmp_path, body))


def test_minimal_connection_uses_iqr_defaults(tmp_path):
    conn = '<Connection name="c" id="c" source="ga" target="ga"></Connection>'
    text, spec, built, c = load(write(tmp_path, SYSTEM.format(connection=conn)))
    d = data(text)["connections"][0]
    assert d["synapse"] == {"type": "fixed", "weight": 1.0}
    assert d["delay"] == {"type": "uniform", "value": 0}
    assert synapses(c["c"], "delay", "gain") == [(0, 0, 0, 1.0)]


# --------------------------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------------------------


def parse(*argv):
    ap = argparse.ArgumentParser(prog="neurosim")
    sub = ap.add_subparsers(dest="command")
    p = add_parser(sub)
    assert p.prog.endswith("import-iqr")
    return ap.parse_args(["import-iqr", *map(str, argv)])


def test_cli_writes_the_output_file(tmp_path, capsys):
    out = tmp_path / "out.yaml"
    args = parse(FIXTURES / "mapped_linear.iqr", "-o", out)
    assert cmd_import(args) == 0
    spec = neurosim.load(out)
    assert sorted(spec.groups()) == ["src_layer", "tgt"]
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "2 group(s), 1 connection(s)" in captured.err


def test_cli_prints_to_stdout_without_output(capsys):
    assert cmd_import(parse(FIXTURES / "topologies.iqr")) == 0
    captured = capsys.readouterr()
    assert captured.out == convert(FIXTURES / "topologies.iqr")
    assert captured.err == ""


def test_cli_bad_input_raises_config_error(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        cmd_import(parse(tmp_path / "missing.iqr"))
    src = write(tmp_path, SYSTEM.format(connection=""))
    with pytest.raises(ConfigError, match="refusing to overwrite"):
        cmd_import(parse(src, "-o", src))


def test_cli_warns_when_the_import_does_not_build(tmp_path, capsys):
    conn = """<Connection name="c" id="c" source="ga" target="ga">
    <Pattern><PatternForeach><All/><All/></PatternForeach></Pattern>
    <Arborization><ArbRandom count="5" initialization_probability="1"/></Arborization>
  </Connection>"""
    out = tmp_path / "out.yaml"
    assert cmd_import(parse(write(tmp_path, SYSTEM.format(connection=conn)), "-o", out)) == 0
    assert out.exists()
    assert "does not build" in capsys.readouterr().err


def test_region_starting_outside_the_group_is_shifted_as_iqr_does(tmp_path):
    body = SYSTEM.format(connection="""<Connection name="c" id="c" source="gb" target="ga">
    <Pattern><PatternMapped><Region xstart="5" ystart="1" width="2" height="1"/><All/>
    </PatternMapped></Pattern>
  </Connection>""").replace("</Process>", """<Group name="b" id="gb">
      <Topology><TopologyRect hcount="4" vcount="1"/></Topology>
    </Group></Process>""")
    text, spec, built, conn = load(write(tmp_path, body))
    # W = 4: xstart - 1 + width = 6 > 4 → xstart = 4 - 2 + 1 = 3 (docs/iqr.md §4.1)
    assert data(text)["connections"][0]["pattern"]["source"] == {"region": [3, 1, 2, 1]}
    # the 2-cell region (cells 2, 3) is mapped onto the single target cell: source point 3.5,
    # rect 1×1 RF around it → cells 3 and 4 (indices 2, 3), distance 0.5 each
    assert synapses(conn["c"], "dist") == [(2, 0, 0.5), (3, 0, 0.5)]
    assert "no <Neuron>" in header(text)
