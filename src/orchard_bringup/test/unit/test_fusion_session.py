"""The whole fusion on a synthetic hover in front of a row: trees, fused detector, evaluation, JSON."""
import json
import math

import numpy as np
import pytest

from fusion_scene import INTR, TREES, T_map_camera, pcp_frame, truth_frame, yolo_frame
from orchard_bringup.fusion import perception_json
from orchard_bringup.fusion.config import FusionConfig
from orchard_bringup.fusion.draw import draw_example, png_bytes
from orchard_bringup.fusion.records import Detection, TruthTree
from orchard_bringup.fusion.session import FusionSession


def run(session, frames=6, crown_clump=True):
    fused = []
    for k in range(frames):
        stamp = 10.0 + k / 15.0
        T = T_map_camera(1.5 + 0.05 * k)
        session.add_truth_frame(truth_frame(stamp, T, TREES))
        extra = []
        if crown_clump and k % 3 == 0:    # a clump of tree 1's crown above the stem: a PCP false positive YOLO must reject
            extra = [Detection("pcp", 1.0, tuple(np.linalg.inv(T)[:3, :3] @ ([1.6, 0.0, 1.2] - T[:3, 3])), 1.3, 0.5,
                               float("nan"), 2.5, point_count=300)]
        fused += session.add_pcp(pcp_frame(stamp, T, TREES, dh=0.02 * (k % 2), extra=extra))
        fused += session.add_yolo(yolo_frame(stamp + 0.001, T, TREES, dh=0.1))
    return fused


# The scene's camera sees three trees across 3.5 m at 2.5 m, wider than orchard_pcp's default ROI
# (+-25 x +-26 deg): its synthetic clusters stand for a pipeline with this ROI (the depth rule of
# frame_eval then counts all three trees as whole in the input).
WIDE_ROI = dict(evaluation_roi_half_angle_x_deg=50.0, evaluation_roi_half_angle_y_deg=30.0)


def new_session(**kw):
    s = FusionSession(FusionConfig(**dict(WIDE_ROI, **kw)), use_gate=False)
    s.set_color_camera(INTR)
    s.set_truth(TREES)
    return s


def test_trees_from_detections_with_heights_and_fused_detector():
    s = new_session()
    fused = run(s)
    assert len(fused) == 6
    assert all(f.gate_mode == "projection" for f in fused)
    assert all(len(f.detections) == 3 for f in fused)              # the clumps rejected, the 3 trees kept
    trees = s.trees()
    assert len(trees) == 3
    for t in trees:
        truth = t["truth"]
        assert truth is not None and math.hypot(t["x"] - truth["x"], t["y"] - truth["y"]) < 0.05
        assert t["height"]["pcp"]["n"] == 6                       # the clump was cut by the MAD rule
        assert t["height"]["pcp"]["mean"] == pytest.approx(truth["height"] + 0.01, abs=1e-6)
        assert t["height"]["yolov3-tiny"]["mean"] == pytest.approx(truth["height"] + 0.1)
        assert truth["height"] + 0.01 < t["height"]["fused"]["mean"] < truth["height"] + 0.05
        assert t["height"]["fused"]["n"] == 12
    # PCP: 3 TP a frame + 2 clumps (FP); fused: the FPs gone
    assert s.scores["pcp"].summary()["precision"] == pytest.approx(18 / 20.)
    assert s.scores["fused"].summary()["precision"] == 1.0
    assert s.scores["fused"].summary()["recall"] == 1.0


def test_perception_json_follows_the_contract(tmp_path):
    s = new_session()
    fused = run(s)
    doc = perception_json.build(s, "live", yolo_info={"yolov3-tiny": dict(layers=24, parameters=8669876)},
                                examples=[dict(file="frames/a.png", stamp=10.0, methods=["pcp"])])
    for key in ("source", "machine", "methods", "trees", "height", "examples"):
        assert key in doc
    m = doc["methods"]
    assert m["yolov3"] == dict(ran=False, reason="no /yolo/detections frame with method yolov3")
    assert m["pcp"]["frames"] == 6 and m["pcp"]["detections"] == 20
    assert m["pcp"]["fps"] == pytest.approx(25.0)
    assert m["pcp"]["evaluation"]["tp"] == 18 and m["pcp"]["evaluation"]["fp"] == 2
    assert m["fused"]["fps"] == pytest.approx(1 / 0.06)
    ev = m["yolov3-tiny"]["evaluation"]
    assert set(ev) >= {"iou_0.25", "iou_0.50", "iou_0.75"}
    assert ev["iou_0.50"]["recall"] == 1.0 and m["yolov3-tiny"]["layers"] == 24
    for meth in ("pcp", "yolov3-tiny", "fused"):
        h = doc["height"][meth]
        assert h["trees_detected"] == 3 and h["mean_error_cm"] is not None
    assert doc["height"]["pcp"]["mean_error_cm"] == pytest.approx(1.0, abs=1e-6)
    assert doc["height"]["yolov3-tiny"]["mean_error_cm"] == pytest.approx(10.0)
    path = tmp_path / "out" / "perception.json"
    perception_json.write_atomic(str(path), doc)
    assert json.loads(path.read_text())["methods"]["pcp"]["ran"] is True
    assert [p.name for p in path.parent.iterdir()] == ["perception.json"]    # no temporary left
    img = draw_example(np.zeros((480, 640, 3), np.uint8), fused[0].drawing)
    assert img.any() and png_bytes(img)[:4] == b"\x89PNG"


def test_map_trees_and_no_yolo():
    s = new_session()
    s.set_map([TruthTree(id=10 + t.id, x=t.x + 0.03, y=t.y, row=0) for t in TREES])
    T = T_map_camera(1.5)
    assert s.add_pcp(pcp_frame(1.0, T, TREES)) == []               # nothing to pair with
    trees = s.trees()
    assert [t["id"] for t in trees] == [10, 11, 12] and all(t["row"] == 0 for t in trees)
    doc = perception_json.build(s)
    assert doc["methods"]["fused"]["ran"] is False and doc["methods"]["yolov3-tiny"]["ran"] is False
    assert doc["methods"]["pcp"]["ran"] is True


def test_gate_closed_frames_do_not_count():
    s = FusionSession(FusionConfig(), use_gate=True)
    T = T_map_camera(1.5)
    s.add_pcp(pcp_frame(1.0, T, TREES))          # before any /mission/recording: closed
    s.set_gate(2.0, True)
    s.add_pcp(pcp_frame(2.5, T, TREES))
    s.set_gate(3.0, False)
    s.add_pcp(pcp_frame(3.5, T, TREES))
    assert s.stats["pcp"].frames == 1 and s.gated_frames == 2


def test_a_frame_delivered_after_the_gate_closed_counts_by_its_stamp():
    """The gate is a step function of the switches' stamps, not of when frames arrive."""
    s = FusionSession(FusionConfig(), use_gate=True)
    T = T_map_camera(1.5)
    s.set_gate(2.0, True)
    s.set_gate(3.0, False)
    s.add_pcp(pcp_frame(2.9, T, TREES))          # late: stamped inside the gate
    s.add_pcp(pcp_frame(3.0, T, TREES))          # at the closing switch: out
    assert s.stats["pcp"].frames == 1 and s.gated_frames == 1


def test_tree_gate_without_camera_info():
    s = FusionSession(FusionConfig(), use_gate=False)
    s.set_map(TREES)
    T = T_map_camera(1.5)
    s.add_pcp(pcp_frame(1.0, T, TREES))
    fused = s.add_yolo(yolo_frame(1.0, T, TREES[:2]))
    assert len(fused) == 1 and fused[0].gate_mode == "tree"
    assert sorted(d.tree_id for d in fused[0].detections) == [0, 1]


def test_pcp_frame_without_pose_is_kept_but_not_placed():
    s = new_session()
    f = pcp_frame(1.0, T_map_camera(1.5), TREES)
    f.T_map_frame = None
    s.add_pcp(f)
    assert s.stats["pcp"].frames == 1 and s.trees() == []


def test_a_true_tree_links_to_one_estimated_tree_only():
    s = new_session()
    s.set_map([TruthTree(id=5, x=0.0, y=0.0), TruthTree(id=6, x=0.3, y=0.0), TruthTree(id=7, x=1.5, y=0.0)])
    links = [t["truth"]["id"] if t["truth"] else None for t in s.trees()]
    assert links == [0, None, 1]


def test_table2_seen_per_method_view():
    # The colour FrameTruth never marks a tree full (its camera is narrower than the depth ROI):
    # PCP and fused are still scored by the depth rule, YOLO (colour) is not.
    s = new_session()
    for k in range(4):
        stamp = 10.0 + k / 15.0
        T = T_map_camera(1.5 + 0.05 * k)
        s.add_truth_frame(truth_frame(stamp, T, TREES, full=False))
        s.add_pcp(pcp_frame(stamp, T, TREES))
        s.add_yolo(yolo_frame(stamp + 0.001, T, TREES, dh=0.1))
    doc = perception_json.build(s, "live")
    assert doc["trees_seen_depth"] == {"0": 4, "1": 4, "2": 4} and doc["trees_seen"] == {}
    assert doc["height"]["pcp"]["trees_scored"] == 3 and doc["height"]["fused"]["trees_scored"] == 3
    assert doc["height"]["yolov3-tiny"]["trees_scored"] == 0 and doc["height"]["yolov3-tiny"]["trees_detected"] == 3
    assert doc["methods"]["pcp"]["evaluation"]["recall"] == 1.0


def test_published_estimate_prefers_fused_then_pcp_and_nan_when_unmeasured():
    from orchard_bringup.fusion.session import published_estimate
    tree = {"id": -1, "row": 2, "x": 1.0, "y": 2.0, "n_views": 3,
            "height": {"yolov3-tiny": {"mean": 2.4, "std": 0.3}, "fused": {"mean": 2.1, "std": 0.05}},
            "trunk_diameter": {"yolov3-tiny": {"mean": 0.2}, "pcp": {"mean": 0.07}},
            "crown_width": {}}
    e = published_estimate(tree)
    assert (e["id"], e["row"], e["n_views"]) == (0, 2, 3)
    assert (e["height"], e["height_sigma"], e["trunk_diameter"]) == (2.1, 0.05, 0.07)
    assert math.isnan(e["crown_width"])


def test_a_tree_counts_the_pcp_views_that_measured_its_stem_alone():
    """A close trunk view gives a trunk diameter without a height; the tree's entry says how many of
    its trunk views were such."""
    s = new_session()
    run(s, crown_clump=False)
    T = T_map_camera(1.5)
    stem = pcp_frame(20.0, T, TREES[:1])
    for d in stem.detections:
        d.height = float("nan")
    s.add_pcp(stem)
    trees = s.trees()
    first = min(trees, key=lambda t: math.hypot(t["x"] - TREES[0].x, t["y"] - TREES[0].y))
    assert first["trunk_diameter"]["pcp"]["n"] == 7 and first["trunk_diameter"]["pcp"]["stem_views"] == 1
    assert first["height"]["pcp"]["n"] == 6
    assert all(t["trunk_diameter"]["pcp"]["stem_views"] == 0 for t in trees if t is not first)
