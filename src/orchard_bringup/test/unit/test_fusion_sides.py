"""Crown width from both sides of a row: the side that reads widest (fusion.sides, FusionSession)."""
import numpy as np
import pytest

from fusion_scene import TREES, T_map_camera, in_camera
from orchard_bringup.fusion.config import FusionConfig
from orchard_bringup.fusion.records import Detection, DetectionFrame, TruthTree
from orchard_bringup.fusion.session import FusionSession
from orchard_bringup.fusion.sides import row_directions, side_of, widest_side

R_MAP_OPTICAL_BACK = np.array([[-1.0, 0, 0], [0, 0, -1.0], [0, -1.0, 0]])   # looking at -y


def test_row_direction_and_sides():
    rows = row_directions([TruthTree(id=0, x=0.0, y=0.0, row=3), TruthTree(id=1, x=3.0, y=0.1, row=3),
                           TruthTree(id=2, x=9.0, y=5.0, row=4)])
    assert set(rows) == {3}                                      # a row of one tree has no direction
    assert abs(rows[3][0]) == pytest.approx(1.0, abs=0.01)
    assert side_of((0.0, 0.0), rows[3], (1.0, -2.0)) == -side_of((0.0, 0.0), rows[3], (1.0, 2.0)) != 0
    assert side_of((0.0, 0.0), None, (1.0, 2.0)) == 0 and side_of((0.0, 0.0), rows[3], None) == 0


def test_widest_side_keeps_the_wider_sides_views():
    assert widest_side([0.9, 0.9, 1.3, 1.2], [1, 1, -1, -1]) == [2, 3]
    assert widest_side([0.9, 1.3], [1, 1]) == [0, 1]              # one side: all
    assert widest_side([0.9, 1.3, 1.0], [1, 0, 1]) == [0, 1, 2]   # unknown sides count as one side


def frame(stamp, T, tree, crown):
    d = Detection("pcp", 1.0, in_camera(T, (tree.x, tree.y, 0.0)), tree.height, crown, 0.06, 2.5, point_count=900)
    return DetectionFrame(stamp, "camera_depth_optical_frame", [d], 0.04, T)


def behind(x, distance=2.5, z=1.2):
    T = np.eye(4)
    T[:3, :3] = R_MAP_OPTICAL_BACK
    T[:3, 3] = (x, distance, z)
    return T


@pytest.mark.parametrize("mapped", [True, False])
def test_a_tree_seen_from_both_lanes_gets_the_wider_sides_crown(mapped):
    """Its branch reaches toward the far lane: the near lane reads 0.9 m, the far one 1.3 m."""
    s = FusionSession(FusionConfig(), use_gate=False)
    if mapped:
        s.set_map([TruthTree(id=t.id, x=t.x, y=t.y, row=0) for t in TREES])
    tree = TREES[1]
    for k in range(3):
        s.add_pcp(frame(10.0 + k, T_map_camera(tree.x + 0.1 * k), tree, 0.9))
    for k in range(2):
        s.add_pcp(frame(20.0 + k, behind(tree.x - 0.1 * k), tree, 1.3))
    entry = min(s.trees(), key=lambda t: abs(t["x"] - tree.x))
    crown = entry["crown_width"]["pcp"]
    if mapped:
        assert (crown["mean"], crown["n"], crown["sides"]) == (pytest.approx(1.3), 2, 2)
    else:        # no rows known: one side, every view
        assert (crown["mean"], crown["n"], crown["sides"]) == (pytest.approx(1.06), 5, 0)
    assert entry["height"]["pcp"]["n"] == 5                      # the other quantities keep every view
