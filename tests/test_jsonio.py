"""neurosim.jsonio: the JSON default and the atomic writes."""

import datetime as dt
import json

import numpy as np
import pytest

from neurosim.jsonio import json_default, write_json, write_text


def test_json_default_converts_numpy_sets_tuples_and_dates_and_refuses_the_rest():
    data = {"a": np.float32(0.5), "b": np.arange(3), "c": (1, 2), "d": {3},
            "e": dt.date(2024, 5, 6), "f": np.bool_(True)}
    assert json.loads(json.dumps(data, default=json_default)) == {
        "a": 0.5, "b": [0, 1, 2], "c": [1, 2], "d": [3], "e": "2024-05-06", "f": True}
    with pytest.raises(TypeError, match="cannot write object as JSON"):
        json.dumps({"x": object()}, default=json_default)


def test_writes_replace_the_file_whole(tmp_path):
    path = tmp_path / "r.json"
    path.write_text("old")
    write_json(path, {"x": np.int64(3)}, indent=None)
    assert path.read_text() == '{"x": 3}\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.json"]  # no .part left behind
    with pytest.raises(TypeError):
        write_json(path, {"x": object()})
    assert path.read_text() == '{"x": 3}\n'  # a failed write leaves the old file
    write_text(tmp_path / "t.md", "| a |\n")
    assert (tmp_path / "t.md").read_text() == "| a |\n"
