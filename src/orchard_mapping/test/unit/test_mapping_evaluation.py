"""orchard_mapping.evaluation and .plot: matching, the report's localisation keys, files."""
import csv
import json
import math

import numpy as np
import pytest

from orchard_mapping import evaluation
from orchard_mapping.evaluation import TreeXY


def grid(rows=3, per_row=5, dx=1.5, dy=4.0):
    return [TreeXY(id=r * per_row + j, x=j * dx, y=r * dy, row=r) for r in range(rows) for j in range(per_row)]


def test_perfect_estimates():
    truths = grid()
    result = evaluation.evaluate([TreeXY(t.id, t.x + 0.01, t.y - 0.02, t.row) for t in truths], truths)
    d = result.to_dict()
    assert (d["found"], d["missed"], d["spurious"]) == (15, 0, 0)
    assert d["max_deviation_m"] == pytest.approx(math.hypot(0.01, 0.02))
    assert d["mean_deviation_m"] == pytest.approx(math.hypot(0.01, 0.02))
    assert d["max_abs_dx_m"] == pytest.approx(0.01)
    assert d["max_abs_dy_m"] == pytest.approx(0.02)
    assert d["rows_correct"] and d["trees_in_wrong_row"] == 0
    assert evaluation.meets_paper(result)
    assert list(d)[:5] == ["found", "missed", "spurious", "max_deviation_m", "mean_deviation_m"]


def test_missed_spurious_and_gating():
    truths = grid(1, 3)
    estimates = [TreeXY(0, 0.0, 0.0, 0), TreeXY(1, 1.5 + 0.9, 0.0, 0), TreeXY(2, 3.0, 0.1, 0),
                 TreeXY(3, 10.0, 10.0, 0)]
    result = evaluation.evaluate(estimates, truths, match_distance=0.75)
    assert (result.found, result.missed, result.spurious) == (2, 1, 2)
    assert result.max_deviation_m == pytest.approx(0.1)
    assert not evaluation.meets_paper(result)


def test_one_to_one_assignment_prefers_the_global_optimum():
    truths = [TreeXY(0, 0.0, 0.0), TreeXY(1, 1.0, 0.0)]
    # Greedy nearest-first would give estimate 0 to truth 1 and leave truth 0 unmatched.
    estimates = [TreeXY(0, 0.6, 0.0), TreeXY(1, 1.7, 0.0)]
    result = evaluation.evaluate(estimates, truths, match_distance=0.75)
    assert result.found == 2
    assert sorted((m.estimate, m.truth) for m in result.matches) == [(0, 0), (1, 1)]


def test_rows_are_compared_as_a_partition():
    truths = grid(2, 3)
    # Same grouping, row ids swapped (row direction estimated with the other sign): right.
    swapped = [TreeXY(t.id, t.x, t.y, 1 - t.row) for t in truths]
    assert evaluation.evaluate(swapped, truths).rows_correct
    # One tree put in the other row: wrong.
    wrong = [TreeXY(t.id, t.x, t.y, t.row if t.id != 2 else 1) for t in truths]
    r = evaluation.evaluate(wrong, truths)
    assert not r.rows_correct and r.trees_in_wrong_row == 1
    # Two estimated rows for one true row: wrong.
    split = [TreeXY(t.id, t.x, t.y, t.row if t.id != 0 else 7) for t in truths]
    assert not evaluation.evaluate(split, truths).rows_correct


def test_empty_inputs():
    r = evaluation.evaluate([], grid(1, 2))
    assert (r.found, r.missed, r.spurious, r.max_deviation_m) == (0, 2, 0, None)
    assert not r.rows_correct
    with pytest.raises(ValueError, match="match_distance"):
        evaluation.match_trees(grid(1, 1), grid(1, 1), 0.0)


def test_files(tmp_path):
    truths = grid(1, 3)
    estimates = [TreeXY(0, 0.02, 0.0, 0, 2.1, 1.2), TreeXY(1, 3.0, 0.0, 0, 1.8, float("nan"))]
    result = evaluation.evaluate(estimates, truths)
    path = tmp_path / "trees.csv"
    evaluation.write_trees_csv(str(path), estimates, truths, result)
    rows = list(csv.DictReader(open(path)))
    assert [r["truth_id"] for r in rows] == ["0", "2", "1"]  # the missed tree last
    assert rows[0]["deviation"] == "0.0200" and rows[1]["crown_width"] == ""
    evaluation.write_json(str(tmp_path / "l.json"), {"a": np.float64(1.5), "b": [np.int64(2)]})
    assert json.load(open(tmp_path / "l.json")) == {"a": 1.5, "b": [2]}
    assert evaluation.finite_or_none(float("nan")) is None


def test_top_view_png(tmp_path):
    from orchard_mapping.plot import row_lines_from, top_view_png
    truths = grid(2, 3)
    estimates = [TreeXY(t.id, t.x + 0.02, t.y, t.row) for t in truths]
    lines = row_lines_from(estimates, 0.0)
    assert len(lines) == 2 and lines[0][0][1] == pytest.approx(0.0) and lines[0][1][0] == pytest.approx(3.02)
    voxels = np.random.default_rng(0).uniform(0, 3, (500, 3))
    path = tmp_path / "top.png"
    top_view_png(str(path), voxels, estimates, truths, lines, scouting=[(0, 0), (1, 0)],
                 collection=[(0, 1, -1.57)], lane=[(0, 2), (3, 2)], title="test")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
