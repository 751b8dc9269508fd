import numpy as np

from fusion_scene import INTR, TREES, T_map_camera, true_box
from orchard_bringup.fusion.fused_detector import combine_height, fused_detection, gate_by_projection, gate_by_tree
from orchard_plumbing.transforms import invert
from orchard_bringup.fusion.records import Detection

K = INTR


def test_clusters_under_a_yolo_box_are_kept_others_rejected():
    T = T_map_camera(0.0)
    boxes = [true_box(T, TREES[0]), true_box(T, TREES[1])]
    stems = [(0.0, 0.0, 0.0),          # tree 0: whole
             (1.5, 0.0, 0.0),          # tree 1: whole
             (-1.5, 0.1, 0.0),         # ground vegetation / a tree YOLO did not confirm
             (0.05, 0.0, 0.0)]         # a crown clump of tree 0 (short)
    pairs, projected = gate_by_projection(stems, [1.8, 2.1, 1.4, 1.3], [1.0, 1.0, 0.6, float("nan")], boxes,
                                          [0.9, 0.8], invert(T), K, 0.3, 0.1, 0.5)
    assert sorted((i, j) for i, j, _ in pairs) == [(0, 0), (1, 1)]
    assert all(p is not None for p in projected)


def test_low_score_box_gates_nothing_and_matching_is_one_to_one():
    T = T_map_camera(0.0)
    box = [true_box(T, TREES[0])]
    pairs, _ = gate_by_projection([(0, 0, 0)], [1.8], [1.0], box, [0.05], invert(T), K, 0.3, 0.1, 0.5)
    assert pairs == []
    pairs, _ = gate_by_projection([(0, 0, 0), (0.02, 0, 0)], [1.8, 1.75], [1.0, 1.0], box, [0.9], invert(T), K,
                                  0.3, 0.1, 0.5)
    assert len(pairs) == 1


def test_gate_by_tree_pairs_the_same_tree():
    pairs = gate_by_tree([0, 1, -1, 2], [1, 0, 2], [0.9, 0.5, 0.05], 0.1)
    assert sorted((i, j) for i, j, _ in pairs) == [(0, 1), (1, 0)]


def test_fused_detection_combines_heights():
    assert combine_height(2.0, float("nan"), 0.05, 0.1) == 2.0
    assert combine_height(float("nan"), 2.4, 0.05, 0.1) == 2.4
    assert np.isclose(combine_height(2.0, 2.5, 0.05, 0.1), (400 * 2.0 + 100 * 2.5) / 500)
    p = Detection("pcp", 1.0, (0, 0, 2.5), 2.0, 0.9, 0.05, 2.5, point_count=800)
    y = Detection("yolov3-tiny", 0.7, (0, -1, 2.5), 2.5, 1.1, float("nan"), 2.5, box=(10, 20, 110, 300))
    f = fused_detection(p, y, 4, 0.05, 0.1)
    assert f.method == "fused" and f.tree_id == 4 and f.box == (10, 20, 110, 300)
    assert f.position == (0, 0, 2.5) and f.point_count == 800 and np.isclose(f.confidence, 0.7)
    assert np.isclose(f.height, 2.1)


def test_a_thin_leafless_cluster_under_a_wide_box_is_kept():
    T = T_map_camera(0.0)
    box = [true_box(T, TREES[0])]                      # crown 1.0 m wide with every twig
    pairs, _ = gate_by_projection([(0.0, 0.0, 0.0)], [1.75], [0.2], box, [0.9], invert(T), K, 0.5, 0.1, 0.5)
    assert len(pairs) == 1 and pairs[0][2] > 0.9
    pairs, _ = gate_by_projection([(0.9, 0.0, 0.0)], [1.75], [0.2], box, [0.9], invert(T), K, 0.5, 0.1, 0.5)
    assert pairs == []                                  # its stem outside the box
