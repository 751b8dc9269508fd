"""atomic_io: a target is the old file or the new one, never a mix."""
import json
import os

import pytest

from orchard_plumbing import atomic_io


def test_json_lands_whole_and_readable(tmp_path):
    path = tmp_path / "sub" / "out.json"
    atomic_io.write_json(str(path), {"a": 1})
    assert json.loads(path.read_text()) == {"a": 1}
    assert oct(os.stat(path).st_mode & 0o777) == oct(0o644)
    assert [p.name for p in path.parent.iterdir()] == ["out.json"]


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temp(tmp_path):
    path = tmp_path / "out.json"
    path.write_text("old")
    with pytest.raises(ValueError):
        atomic_io.write_json(str(path), {"x": float("nan")})      # strict JSON refuses NaN
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]
