"""Untrusted system files: alias bombs, recursive aliases, deep nesting, sizes that cannot fit."""

import re
import time

import pytest

from neurosim.cli import main
from neurosim.spec import yamlio

#: nine levels of nine aliases: 9**9 (about 4e8) strings once expanded
BOMB = "neurosim: 1\na: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
    f"{n}: &{n} [{', '.join([f'*{p}'] * 9)}]\n"
    for p, n in zip("abcdefgh", "bcdefghi", strict=True))


@pytest.fixture(autouse=True)
def _machine_memory(monkeypatch):
    """The limit is the machine's available memory unless a test sets one."""
    monkeypatch.delenv("NEUROSIM_MEMORY_LIMIT", raising=False)


def _validate(path, capsys):
    code = main(["validate", str(path)])
    out = capsys.readouterr()
    assert "Traceback" not in out.err
    return code, out.out, out.err


def test_alias_bomb_is_refused_at_once_at_its_alias(write, capsys):
    _validate(write("neurosim: 1\n", "warm.yaml"), capsys)  # the imports, once
    p = write(BOMB)
    t0 = time.perf_counter()
    code, _, err = _validate(p, capsys)
    assert time.perf_counter() - t0 < 2.0  # unguarded, its 10^9 nodes took minutes
    assert code == 2, err
    # b..e add 9 + 81 + ... nodes; the first alias of f (line 7) crosses 100,000
    assert err.startswith(f"{p}:7:8: error: alias '*e' expands the document past 100,000"), err


def test_recursive_alias_is_refused_with_its_line(write, capsys):
    p = write("neurosim: 1\nprocesses: &p\n  a: 1\n  q: *p\n")
    code, _, err = _validate(p, capsys)
    assert code == 2, err
    assert err.startswith(f"{p}:4:6: error: recursive alias '*p'"), err
    p = write("neurosim: 1\nx: &p [1, [2, *p]]\n", "flow.yaml")
    code, _, err = _validate(p, capsys)
    assert code == 2 and err.startswith(f"{p}:2:15: error: recursive alias '*p'"), err


@pytest.mark.parametrize("depth", [150, 1500])  # libyaml itself stops at 1000
def test_deep_nesting_is_refused(write, capsys, depth):
    p = write("neurosim: 1\nx: " + "[" * depth + "]" * depth + "\n")
    code, _, err = _validate(p, capsys)
    assert code == 2 and err.startswith(f"{p}:2:{4 + yamlio.DEPTH_LIMIT - 1}: error: nesting "
                                        f"deeper than {yamlio.DEPTH_LIMIT} levels"), err


def test_aliases_within_the_limits_still_work():
    text = ("neurosim: 1\nbase: &b {x: 1, y: [1, 2]}\nm: {<<: *b, z: 3}\nn: *b\n"
            "deep: &d " + "[" * 50 + "]" * 50 + "\nagain: [*d]\n")
    data, pos = yamlio.parse(text, "t.yaml")
    assert data["m"] == {"x": 1, "y": [1, 2], "z": 3} and data["n"] == data["base"]
    assert pos[("n", "y", 1)][0].line == 2  # an alias's values are where the anchor wrote them
    assert yamlio._parse(yamlio._Loader, text, "t.yaml") == (data, pos)
    assert yamlio._parse(yamlio._FastLoader, text, "t.yaml") == (data, pos)


@pytest.mark.parametrize("text", [BOMB, "x: &p [1, [2, *p]]\n", "x: " + "[" * 120 + "]" * 120,
                                  "a: &a " + "[" * 95 + "]" * 95 + "\nb: [[[[[[[[*a]]]]]]]]\n"])
def test_the_c_composer_hands_what_it_cannot_count_to_the_python_one(text):
    with pytest.raises(yamlio._Recompose):
        yamlio._parse(yamlio._FastLoader, text, "t.yaml")


def test_an_include_bomb_is_refused_at_the_include(tmp_path, capsys):
    # five files, each including the next five times: 5 + 25 + 125 reads cross the limit of 100
    for name, nxt in zip("abcd", "bcde", strict=True):
        (tmp_path / f"{name}.yaml").write_text(f"include: [{', '.join([nxt + '.yaml'] * 5)}]\n")
    (tmp_path / "e.yaml").write_text("neurosim: 1\n")
    code, _, err = _validate(tmp_path / "a.yaml", capsys)
    assert code == 2 and re.match(rf"{tmp_path}/d\.yaml:1:\d+: error: include\.\d: more than "
                                  r"100 included files", err), err


def test_a_diamond_of_includes_is_fine(tmp_path, capsys):
    (tmp_path / "common.yaml").write_text("neurosim: 1\nseed: 3\n")
    (tmp_path / "layer.yaml").write_text(
        "include: [common.yaml]\nprocesses:\n  p:\n    groups:\n      a: {shape: 2}\n")
    (tmp_path / "main.yaml").write_text("include: [common.yaml, layer.yaml]\n")
    code, out, err = _validate(tmp_path / "main.yaml", capsys)
    assert code == 0, err


# --- sizes that cannot fit -------------------------------------------------------------------

TWO_GROUPS = ("neurosim: 1\nprocesses:\n  p:\n    groups:\n      a: {{shape: {a}}}\n"
              "      b: {{shape: {b}}}\nconnections:\n  - {{source: a, target: b{extra}}}\n")


def test_a_group_that_cannot_fit_is_refused_at_its_shape(write, capsys):
    p = write("neurosim: 1\nprocesses:\n  p:\n    groups:\n      a: {shape: [10000000, 1000000]}\n")
    for argv in (["validate", str(p)], ["run", "--no-trace", "-q", str(p)]):
        t0 = time.perf_counter()
        code = main(argv)
        err = capsys.readouterr().err
        assert code == 2 and time.perf_counter() - t0 < 3.0, err
        assert re.match(rf"{p}:5:18: error: processes\.p\.groups\.a\.shape: group 'a' of "
                        r"10,000,000,000,000 cells needs ~[\d,.]+ GiB; the system needs ~[\d,.]+ "
                        r"GiB in all, more than the [\d,.]+ GiB of available memory \(set "
                        "NEUROSIM_MEMORY_LIMIT", err), err


def test_a_connection_that_cannot_fit_is_refused_at_its_entry(write, capsys):
    p = write(TWO_GROUPS.format(a="[3000, 1000]", b="[3000, 1000]", extra=""))
    t0 = time.perf_counter()
    code, _, err = _validate(p, capsys)
    assert code == 2 and time.perf_counter() - t0 < 3.0, err
    assert err.startswith(f"{p}:8:5: error: connections.0: connection 'a->b' of "
                          "9,000,000,000,000 synapses needs ~"), err


@pytest.mark.parametrize("shape", ["[1" + "0" * 400 + "]", "[2, 1" + "0" * 30 + "]"])
def test_sizes_beyond_any_integer_type_are_refused(write, capsys, shape):
    p = write(TWO_GROUPS.format(a=shape, b=2, extra=""))
    code, _, err = _validate(p, capsys)
    assert code == 2 and err.startswith(f"{p}:8:5: error: connections.0: connection 'a->b' of "
                                        f"{'2.00e400' if len(shape) > 100 else '4.00e30'} "
                                        "synapses needs ~"), err
    p = write(TWO_GROUPS.format(a=shape, b=2, extra="").split("connections")[0], "alone.yaml")
    code, _, err = _validate(p, capsys)
    assert code == 2 and err.startswith(f"{p}:5:18: error: processes.p.groups.a.shape: group "
                                        f"'a' of {'1.00e400' if len(shape) > 100 else '2.00e30'} "
                                        "cells needs ~"), err


def test_sparse_sites_beyond_ints_are_refused(write, capsys):
    p = write("neurosim: 1\nprocesses:\n  p:\n    groups:\n      a: {topology: {type: sparse, "
              "points: [[1, 1], [10000000000000000000000, 2]]}}\n")
    code, _, err = _validate(p, capsys)
    assert code == 2 and err.startswith(f"{p}:5:21: error: processes.p.groups.a.topology: "
                                        "sparse site coordinates must be at most"), err


def test_a_schedule_cycle_too_long_to_build_is_refused(write, capsys):
    p = write("neurosim: 1\nprocesses:\n  p:\n    every: 1000000000000000000000000\n"
              "    groups:\n      a: {shape: 2}\n")
    t0 = time.perf_counter()
    code, _, err = _validate(p, capsys)
    assert code == 2 and time.perf_counter() - t0 < 3.0, err
    assert err.startswith(f"{p}:4:12: error: processes.p.every: the processes' every "
                          "(1.00e24) give a schedule cycle of 1.00e24 ticks; at most 10,000"), err


def test_the_limit_can_be_set_in_the_environment(root, capsys, monkeypatch):
    path = root / "systems" / "examples" / "wta_ring.yaml"
    monkeypatch.setenv("NEUROSIM_MEMORY_LIMIT", "1M")
    code, _, err = _validate(path, capsys)
    assert code == 2 and "more than the 0.0 GiB of NEUROSIM_MEMORY_LIMIT" in err, err
    monkeypatch.setenv("NEUROSIM_MEMORY_LIMIT", "2 GiB")
    code, out, err = _validate(path, capsys)
    assert code == 0, err
    assert re.fullmatch(rf"{path}: ok \(3 groups, 49 cells, 4 connections, 144 synapses, "
                        r"0 modules, ~[\d.]+ MiB\)\n", out), out
    monkeypatch.setenv("NEUROSIM_MEMORY_LIMIT", "lots")
    code, _, err = _validate(path, capsys)
    assert code == 2 and err.startswith("<environment> NEUROSIM_MEMORY_LIMIT: error: "), err


def test_running_out_of_memory_within_the_limit_names_the_connection(write, capsys,
                                                                     monkeypatch):
    # the limit above the machine: numpy's allocation of the 9e14 pairs (14 PB, beyond any
    # address space, so even an always-overcommitting kernel refuses it) fails at once
    monkeypatch.setenv("NEUROSIM_MEMORY_LIMIT", "10000000T")
    p = write(TWO_GROUPS.format(a="[30000, 1000]", b="[30000, 1000]", extra=""))
    code, _, err = _validate(p, capsys)
    assert code == 1, err
    assert err.startswith(f"error: out of memory building connection 'a->b' ({p}:8:5): "
                          "Unable to allocate"), err


# --- the closed-form counts and the memory model ---------------------------------------------

TORUS = ("neurosim: 1\nprocesses:\n  p:\n    groups:\n"
         "      a: {shape: [7, 5], topology: {type: rect, wrap_x: true, wrap_y: true}}\n"
         "      b: {shape: [6, 4], topology: {type: rect, wrap_x: true, wrap_y: true}}\n"
         "connections:\n  - {source: a, target: b, pattern: PATTERN, arborization: ARB}\n")


@pytest.mark.parametrize("pattern", [
    "all_to_all", "{type: foreach, source: {region: [2, 2, 3, 2]}, target: {points: "
    "[[1, 1], [2, 1], [2, 1], [9, 9]]}}", "{type: tuples, tuples: [{source: [[1, 1], [3, 2]], "
    "target: [[2, 2]]}]}", "{type: mapped, mode: center}"])
@pytest.mark.parametrize("arb", ["rect", "{type: rect, width: 3, height: 2}",
                                 "{type: ellipse_window, outer_width: 3, outer_height: 3}",
                                 "{type: random, count: 4}", "all"])
def test_counts_are_exact_where_no_edge_or_chance_thins_them(pattern, arb):
    import warnings

    import neurosim
    from neurosim.build import build
    from neurosim.build.estimate import estimate

    spec = neurosim.loads(TORUS.replace("PATTERN", pattern).replace("ARB", arb))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the point (9, 9) is dropped with a warning
        built = build(spec, backend="numpy")
    n = built.connections["a->b"].n
    est = estimate(spec).synapses["a->b"]
    # a rectangle's count is exact, the ellipse's its bounding box; mapped's 7x5 -> 6x4 maps
    # onto real points, where a width-w rectangle may span w + 1 cells
    exact = "ellipse" not in arb and ("mapped" not in pattern or arb == "all" or
                                      "random" in arb)
    assert est == n if exact else est >= n, (est, n)


def test_the_estimates_bound_the_shipped_systems(root):
    import neurosim
    from neurosim.build import build
    from neurosim.build.estimate import estimate

    for name in ("synthant.yaml", "examples/wta_ring.yaml", "examples/delay_line.yaml"):
        spec = neurosim.load(root / "systems" / name)
        est, built = estimate(spec), build(spec, backend="numpy")
        assert sum(est.cells.values()) == built.n_cells
        for cname, c in built.connections.items():
            assert est.synapses[cname] >= c.n, cname


def test_the_memory_estimate_bounds_a_large_build():
    import neurosim
    from neurosim.build import build
    from neurosim.build.estimate import estimate
    from tests._alloc import peak_allocated

    spec = neurosim.loads(TWO_GROUPS.format(a="[1000, 1]", b="[1000, 1]", extra=""))
    peak = peak_allocated(lambda: build(spec, backend="numpy"))  # 1e6 synapses
    assert peak <= estimate(spec).total <= 2 * peak, (peak, estimate(spec).total)


def test_integers_beyond_pythons_digit_limit(write, capsys):
    p = write("neurosim: 1\nseed: 1" + "0" * 5000 + "\n")
    code, _, err = _validate(p, capsys)
    assert code == 2 and err.startswith(f"{p}:2:7: error: integer of 5,001 characters; at "
                                        "most 4,300 digits"), err
    big = "1" + "0" * 4000  # a product of two has 8001 digits: too many for str()
    p = write(f"neurosim: 1\nprocesses:\n  p:\n    groups:\n      a: {{shape: [{big}, {big}]}}\n")
    code, _, err = _validate(p, capsys)
    assert code == 2 and "group 'a' of 1.00e8000 cells needs ~" in err, err


def test_long_delays_on_many_cells_are_refused_at_the_delay(write, capsys, monkeypatch):
    monkeypatch.setenv("NEUROSIM_MEMORY_LIMIT", "1G")  # the rings: 3 x 1001 x 100,000 words
    p = write("neurosim: 1\nprocesses:\n  p:\n    groups:\n      a: {shape: 100000}\n"
              "connections:\n  - {source: a, target: a, pattern: one_to_one,\n"
              "     delay: {type: uniform, value: 1000}}\n")
    code, _, err = _validate(p, capsys)
    assert code == 2 and err.startswith(
        f"{p}:8:13: error: connections.0.delay: the input rings of 100,000 cells × 1001 delay "
        "slots (connection 'a->a' delays up to 1000 ticks) need ~2.2 GiB"), err
