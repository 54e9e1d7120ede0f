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
    assert time.perf_counter() - t0 < 0.1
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
