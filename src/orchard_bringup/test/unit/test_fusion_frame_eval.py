import numpy as np
import pytest

from fusion_scene import INTR, TREES, T_map_camera, truth_frame
from orchard_bringup.fusion.config import FusionConfig
from orchard_bringup.fusion.frame_eval import (ClusterScore, YoloScore, depth_full_trees, is_full_tree, roi_filter,
                                               score_clusters, yolo_truth_boxes)
from orchard_bringup.fusion.records import TruthBox, TruthFrame

# The depth rule is tested at a 26 deg vertical ROI (the angles below are worked out for it).
CFG = FusionConfig(evaluation_roi_half_angle_y_deg=26.0)
TRUTH = {t.id: t for t in TREES}


def test_full_tree_needs_view_and_visibility_and_range_only_for_depth():
    assert is_full_tree(TruthBox(0, (0, 0, 1, 1), True, True, 0.9), 0.5)
    assert not is_full_tree(TruthBox(0, (0, 0, 1, 1), False, True, 0.9), 0.5)
    assert is_full_tree(TruthBox(0, (0, 0, 1, 1), True, False, 0.9), 0.5)       # YOLO: colour, crown past 3 m
    assert not is_full_tree(TruthBox(0, (0, 0, 1, 1), True, False, 0.9), 0.5, depth=True)
    assert not is_full_tree(TruthBox(0, (0, 0, 1, 1), True, True, 0.2), 0.5)


def test_cluster_tp_fp_fn_by_the_paper_rule():
    tf = truth_frame(1.0, T_map_camera(1.5), TREES)
    stems = [(0.05, 0.0),       # tree 0, whole: TP
             (1.5, 0.1),        # tree 1 but only a crown clump (1.0 m of 2.1 m): FP
             (0.1, 0.05),       # tree 0 again: FP (one TP per tree and frame)
             (5.0, 0.0)]        # nothing there: FP
    s = score_clusters(stems, [1.75, 1.0, 1.8, 2.0], tf, TRUTH, CFG)
    assert (s["tp"], s["fp"], s["fn"]) == (1, 3, 2)            # trees 1 and 2 missed
    assert s["matched"] == [0, -1, -1, -1]


def test_partial_tree_is_neither_tp_nor_fn():
    tf = truth_frame(1.0, T_map_camera(1.5), TREES, full=False)
    s = score_clusters([(0.0, 0.0)], [1.8], tf, TRUTH, CFG)
    assert (s["tp"], s["fp"], s["fn"]) == (0, 1, 0)


def test_fn_only_inside_the_pcp_roi_window():
    tf = TruthFrame(1.0, 640, 480, [TruthBox(0, (10, 100, 60, 400), True, True, 1.0),     # at the image border
                                    TruthBox(1, (250, 100, 390, 400), True, True, 1.0)])
    assert [t.tree_id for t in roi_filter(tf.trees, INTR, 25.0, 26.0)] == [1]
    assert len(roi_filter(tf.trees, None, 25.0, 26.0)) == 2
    s = score_clusters(np.zeros((0, 2)), [], tf, TRUTH, CFG, INTR)
    assert s["fn"] == 1


def test_yolo_truth_follows_the_labelling_rule():
    tf = TruthFrame(1.0, 640, 480, [TruthBox(0, (0, 0, 100, 300), False, True, 0.9),
                                    TruthBox(1, (100, 0, 200, 300), True, True, 0.1),     # hidden
                                    TruthBox(2, (200, 0, 205, 300), True, True, 0.9)])    # a sliver
    g = yolo_truth_boxes(tf, CFG, 640, 480)
    assert g.tolist() == [[0, 0, 100, 300]]
    assert len(yolo_truth_boxes(tf, CFG)) == 2          # image size unknown: no side check


def test_yolo_score_at_the_three_ious():
    ys = YoloScore()
    gt = [[100, 100, 200, 400]]
    ys.add([[100, 100, 200, 400], [400, 100, 500, 400]], [0.9, 0.3], gt)          # one exact, one FP
    ys.add([[110, 130, 200, 400]], [0.8], gt)                                     # IoU 0.81
    ys.add([[100, 100, 200, 220]], [0.7], gt)                                     # IoU 0.4
    s = ys.summary()
    assert s["frames"] == 3
    assert (s["iou_0.25"]["tp"], s["iou_0.25"]["fp"], s["iou_0.25"]["fn"]) == (3, 1, 0)
    assert (s["iou_0.50"]["tp"], s["iou_0.50"]["fn"]) == (2, 1)
    assert (s["iou_0.75"]["tp"], s["iou_0.75"]["fn"]) == (2, 1)
    assert s["iou_0.25"]["precision"] == pytest.approx(0.75) and s["iou_0.25"]["recall"] == 1.0
    assert s["iou_0.25"]["ap"] == pytest.approx(1.0)       # the FP has the lowest score
    assert s["iou_0.50"]["ap"] == pytest.approx(2 / 3)


def test_cluster_score_sums_frames():
    c = ClusterScore()
    c.add(dict(tp=2, fp=1, fn=1))
    c.add(dict(tp=1, fp=0, fn=0))
    assert c.summary() == dict(frames=2, tp=3, fp=1, fn=1, precision=0.75, recall=0.75)
    assert ClusterScore().summary()["precision"] is None


# Depth rule (PCP and fused): tree 0 is 1.8 m tall with a 1.0 m crown; a camera at half its height.
def colour_truth(T, visible=1.0, trees=TREES):
    """FrameTruth as the narrower colour camera gives it at 2-3 m: no tree fully in view or in range."""
    return TruthFrame(1.0, 640, 480, [TruthBox(t.id, (0, 0, 1, 1), False, False, visible) for t in trees])


def test_depth_rule_counts_the_tree_whole_inside_the_roi_only():
    T = T_map_camera(0.0, distance=2.5, z=0.9)
    assert depth_full_trees(TRUTH, colour_truth(T), T, CFG) == {0}     # trees 1 and 2 cut by the ROI's side
    wide = FusionConfig(evaluation_roi_half_angle_x_deg=70.0, evaluation_roi_half_angle_y_deg=26.0)
    assert depth_full_trees(TRUTH, colour_truth(T), T, wide) == {0, 2}    # tree 1's top (2.1 m): 25.6 deg up


def test_depth_rule_keeps_the_pcp_boundary_margin():
    # Top 0.9 m above the axis at 1.887 m: 25.5 deg, inside the 26 deg ROI but 1.8 cm from its plane.
    T = T_map_camera(0.0, distance=1.887, z=0.9)
    assert 0 not in depth_full_trees(TRUTH, colour_truth(T), T, CFG)
    assert 0 in depth_full_trees(TRUTH, colour_truth(T), T, FusionConfig(evaluation_roi_boundary_margin=0.0, evaluation_roi_half_angle_y_deg=26.0))
    T = T_map_camera(0.0, distance=1.7, z=0.9)                           # 27.9 deg: outside whatever the margin
    assert 0 not in depth_full_trees(TRUTH, colour_truth(T), T, FusionConfig(evaluation_roi_boundary_margin=0.0, evaluation_roi_half_angle_y_deg=26.0))


def test_depth_rule_wants_the_axis_in_range_not_the_far_crown():
    T = T_map_camera(0.0, distance=2.8, z=0.9)     # crown's far side at 3.3 m: FrameTruth's in_depth_range is false
    assert 0 in depth_full_trees(TRUTH, colour_truth(T), T, CFG)
    T = T_map_camera(0.0, distance=3.1, z=0.9)     # stem and top beyond the 3 m depth range
    assert 0 not in depth_full_trees(TRUTH, colour_truth(T), T, CFG)
    assert 0 in depth_full_trees(TRUTH, colour_truth(T), T, FusionConfig(evaluation_depth_max=3.5))


def test_depth_rule_needs_the_tree_visible():
    T = T_map_camera(0.0, distance=2.5, z=0.9)
    assert depth_full_trees(TRUTH, colour_truth(T, visible=0.2), T, CFG) == set()
    assert depth_full_trees(TRUTH, TruthFrame(1.0, 640, 480, []), T, CFG) == set()   # no box: not judged


def test_depth_rule_follows_a_pitched_camera():
    # Looking 15 deg down from 0.9 m: the top (0.9 m above, at 2.5 m) is at 34.8 deg from the axis.
    T = T_map_camera(0.0, distance=2.5, z=0.9)
    a = np.radians(15.0)
    pitch = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])   # about optical x
    T[:3, :3] = T[:3, :3] @ pitch.T
    assert depth_full_trees(TRUTH, colour_truth(T), T, CFG) == set()


def test_clusters_scored_by_the_depth_rule_with_the_cloud_pose():
    T = T_map_camera(0.0, distance=2.5, z=0.9)
    tf = colour_truth(T)
    s = score_clusters([(0.02, 0.0), (1.5, 0.0)], [1.75, 2.0], tf, TRUTH, CFG, INTR, T_map_depth=T)
    assert (s["tp"], s["fp"], s["fn"], s["rule"]) == (1, 1, 0, "depth")  # tree 1 is cut by the ROI: its cluster a FP
    assert s["full"] == [0] and s["matched"] == [0, -1]
    s = score_clusters([], [], tf, TRUTH, CFG, INTR, T_map_depth=T)
    assert (s["tp"], s["fn"]) == (0, 1)
    s = score_clusters([(0.02, 0.0)], [1.75], tf, TRUTH, CFG, INTR)      # no pose: the colour rule, nothing full
    assert (s["tp"], s["fp"], s["fn"], s["rule"]) == (0, 1, 0, "colour")
