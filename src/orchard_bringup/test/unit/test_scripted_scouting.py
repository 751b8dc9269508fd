import json
import math
import os

import pytest

from orchard_bringup.demo_report import build_report, write_report
from orchard_bringup.scripted_scouting import path_length, row_snake


def test_snake_alternates_direction_and_covers_every_row():
    wps = row_snake(3, 5, 4.0, 1.5, 0.0, 0.0, 0.0, 3.5, overshoot=1.0)
    assert len(wps) == 6
    assert [round(w.y, 6) for w in wps] == [0, 0, 4, 4, 8, 8]
    assert [round(w.x, 6) for w in wps] == [-1, 7, 7, -1, -1, 7]
    assert all(w.z == 3.5 and w.gimbal_pitch == pytest.approx(math.pi / 2) for w in wps)
    assert path_length(wps) == pytest.approx(3 * 8 + 2 * 4)


def test_snake_follows_a_rotated_orchard():
    wps = row_snake(2, 3, 4.0, 2.0, 30.0, 1.0, 2.0, 3.0, overshoot=0.0)
    dx, dy = wps[1].x - wps[0].x, wps[1].y - wps[0].y
    assert math.degrees(math.atan2(dy, dx)) == pytest.approx(30.0)
    assert wps[0].yaw == pytest.approx(math.radians(30.0))


def test_snake_refuses_an_empty_field():
    with pytest.raises(ValueError, match="rows"):
        row_snake(0, 5, 4.0, 1.5, 0.0, 0.0, 0.0, 3.5)


def test_report_marks_what_did_not_run_and_is_written_whole(tmp_path):
    world = {"rows": 3, "trees_per_row": 5, "row_spacing": 4.0, "tree_spacing": 1.5, "seed": 0,
             "season": "leafy"}
    trees = [{"id": i, "row": i // 5, "x": 1.5 * (i % 5), "y": 4.0 * (i // 5), "height": 2.0,
              "crown_width": 1.0} for i in range(15)]
    mission = {"finished": True, "collisions": 0, "skipped_waypoints": 0, "flight_time_s": 10.0,
               "wall_time_s": 5.0, "path_length_m": {"scouting": 30.0}}
    report = build_report(world, trees, mission, {"depth_frames": 60})
    assert report["detection"]["ran"] is False and report["detection"]["reason"]
    write_report(str(tmp_path), report, trees, [(0, 0), (1, 1)], [(0, 0), (2, 2)])
    with open(os.path.join(tmp_path, "report.json")) as f:
        assert json.load(f)["world"]["trees"] == 15
    assert os.path.getsize(os.path.join(tmp_path, "top_view.png")) > 1000
    assert not [n for n in os.listdir(tmp_path) if n.startswith(".tmp")]
