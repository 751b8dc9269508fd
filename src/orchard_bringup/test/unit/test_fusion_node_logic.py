"""What nodes/tree_fusion does with its messages, without a master: the conversions of
orchard_msgs to the fusion's records and back, the gate switches, the throttled error log, the
example frames and the ~save service's files and answer."""
import json
import math
import os
import threading

import numpy as np
import pytest
import rospy
from orchard_msgs.msg import FrameTruth, RecordingGate, TreeBox, TreeDetection, TreeDetectionArray
from orchard_plumbing import messages
from sensor_msgs.msg import Image

from fusion_scene import INTR, TREES
from orchard_bringup.fusion import ros_conversions as conv
from orchard_bringup.fusion.examples import ExampleFrames, write_examples
from orchard_bringup.fusion.records import Detection, DetectionFrame
from orchard_bringup.fusion.save import ModelInfo, save_perception
from orchard_bringup.fusion.throttled_log import ThrottledLog, guarded
from test_fusion_session import new_session, run

NAN = float("nan")


def _detection_msg(**kw):
    d = TreeDetection(method="pcp", confidence=0.7, height=1.8, width=0.9, trunk_diameter=0.06, distance=2.5,
                      point_count=900, tree_id=2)
    d.position.x, d.position.y, d.position.z = 0.1, 0.2, 2.5
    d.box_x_min, d.box_y_min, d.box_x_max, d.box_y_max = 10.0, 20.0, 110.0, 220.0
    for k, v in kw.items():
        setattr(d, k, v)
    return d


# -- conversions -------------------------------------------------------------------------------
def test_a_detection_message_becomes_a_detection_and_back():
    d = conv.detection_from_msg(_detection_msg())
    assert d == Detection(method="pcp", confidence=0.7, position=(0.1, 0.2, 2.5), height=1.8, width=0.9,
                          trunk_diameter=0.06, distance=2.5, box=(10.0, 20.0, 110.0, 220.0), point_count=900,
                          tree_id=2)
    m = conv.detection_to_msg(d)
    assert (m.method, m.confidence, m.height, m.point_count, m.tree_id) == ("pcp", 0.7, 1.8, 900, 2)
    assert (m.position.x, m.position.z, m.box_x_max, m.box_y_max) == (0.1, 2.5, 110.0, 220.0)


def test_non_finite_values_become_nan_a_bad_box_zeros_and_a_bad_confidence_zero():
    d = conv.detection_from_msg(_detection_msg(height=math.inf, confidence=NAN, box_y_max=NAN))
    assert math.isnan(d.height) and d.confidence == 0.0 and d.box == (0.0, 0.0, 0.0, 0.0)
    assert math.isnan(conv.finite_or_nan(None)) and conv.finite_or_nan(2) == 2.0


def test_a_detection_frame_asks_for_the_pose_once_its_detections_converted():
    msg = TreeDetectionArray(detections=[_detection_msg()], processing_time=0.04)
    msg.header.stamp, msg.header.frame_id = rospy.Time(12, 500000000), "camera_depth_optical_frame"
    T = np.eye(4)
    f = conv.detection_frame(msg, lambda header: T if header.frame_id == "camera_depth_optical_frame" else None)
    assert (f.stamp, f.frame_id, f.processing_time, len(f.detections)) == (12.5, "camera_depth_optical_frame",
                                                                          0.04, 1)
    assert f.T_map_frame is T
    asked = []
    msg.detections[0].point_count = "many"          # malformed: dropped before any tf wait
    with pytest.raises(ValueError):
        conv.detection_frame(msg, asked.append)
    assert asked == []


def test_a_fused_frame_becomes_a_detection_array():
    f = DetectionFrame(3.25, "camera_depth_optical_frame", [conv.detection_from_msg(_detection_msg(method="fused"))],
                       0.06, None)
    arr = conv.fused_array_msg(f, rospy.Time.from_sec(f.stamp))
    assert arr.header.stamp.to_sec() == 3.25 and arr.header.frame_id == "camera_depth_optical_frame"
    assert arr.processing_time == 0.06 and [d.method for d in arr.detections] == ["fused"]


def test_tree_arrays_become_trees_without_the_unplaceable_ones():
    records = [messages.TreeRecord(id=t.id, row=t.row, x=t.x, y=t.y, z=0.0, height=t.height,
                                   trunk_diameter=t.trunk_diameter, crown_width=t.crown_width) for t in TREES]
    records.append(messages.TreeRecord(id=9, row=0, x=NAN, y=0.0, z=0.0, height=1.0, trunk_diameter=0.1,
                                       crown_width=1.0))
    trees = conv.trees_from_msg(messages.tree_array_msg(records, rospy.Time(1)))
    assert [(t.id, t.x, t.height) for t in trees] == [(t.id, t.x, pytest.approx(t.height)) for t in TREES]


def test_a_frame_truth_takes_the_colour_cameras_image_size():
    msg = FrameTruth(trees=[TreeBox(tree_id=4, x_min=1, y_min=2, x_max=3, y_max=NAN, fully_in_view=True,
                                    in_depth_range=False, visible_fraction=0.5, distance=2.5, height=1.9)])
    msg.header.stamp = rospy.Time(7)
    truth = conv.truth_frame_from_msg(msg, INTR)
    assert (truth.stamp, truth.width, truth.height) == (7.0, 640, 480)
    (box,) = truth.trees
    assert box.tree_id == 4 and box.box[:3] == (1.0, 2.0, 3.0) and math.isnan(box.box[3])
    assert (box.fully_in_view, box.in_depth_range, box.visible_fraction) == (True, False, 0.5)
    before_info = conv.truth_frame_from_msg(msg, None)
    assert (before_info.width, before_info.height) == (0, 0)


def test_gate_switches_use_their_own_stamp():
    on = RecordingGate(recording=True)
    on.header.stamp = rospy.Time(5)
    assert conv.gate_switch(on) == (5.0, True)
    assert conv.gate_switch(RecordingGate(recording=False)) is None     # the initial "off" before the clock
    with pytest.raises(ValueError, match="without a stamp"):
        conv.gate_switch(RecordingGate(recording=True))


def test_published_records_are_the_published_estimates():
    s = new_session()
    run(s)
    records = conv.published_records(s.trees())
    assert len(records) == 3 and all(r.z == 0.0 and r.n_views > 0 for r in records)
    assert [round(r.height, 1) for r in records] == [pytest.approx(round(t.height + 0.05, 1), abs=0.11)
                                                     for t in TREES]


# -- the error log -----------------------------------------------------------------------------
def test_the_log_repeats_a_problem_once_per_period():
    lines, now = [], [0.0]
    log = ThrottledLog(5.0, lambda text, *args: lines.append(text % args), prefix="tree_fusion: ",
                       clock=lambda: now[0])
    log("tf", "no transform %s", "a")
    log("tf", "no transform %s", "b")
    log("image", "bad %d", 1)
    now[0] = 5.0
    log("tf", "no transform %s", "c")
    assert lines == ["tree_fusion: no transform a", "tree_fusion: bad 1", "tree_fusion: no transform c"]


def test_a_guarded_callback_logs_instead_of_raising():
    logged, seen = [], []

    def fail(msg):
        raise KeyError(msg)
    guarded("trees/map", fail, lambda key, text, *args: logged.append((key, text % args)))("m")
    guarded("trees/map", seen.append, None)("ok")
    assert logged == [("trees/map", "trees/map: message dropped: KeyError: 'm'")] and seen == ["ok"]


# -- example frames and the save ---------------------------------------------------------------
def _image(stamp, h=480, w=640):
    m = Image(height=h, width=w, encoding="rgb8", step=3 * w, data=bytes(3 * w * h))
    m.header.stamp = rospy.Time.from_sec(stamp)
    return m


def _fused():
    s = new_session()
    return s, run(s)


def test_an_example_is_kept_when_due_with_its_yolo_image():
    _, fused = _fused()
    ex = ExampleFrames(examples_max=2, example_interval=0.1, image_buffer=15)
    f = fused[0]
    assert not ex.consider(f)                       # no image of its YOLO frame yet
    ex.add_image(f.yolo_stamp, _image(f.yolo_stamp))
    assert ex.consider(f)
    assert not ex.consider(fused[1])                # 1/15 s later: not due
    (kept,) = ex.kept()
    assert kept["stamp"] == f.stamp and kept["rgb"].shape == (480, 640, 3) and kept["drawing"] is f.drawing
    assert not ExampleFrames(0, 0.0, 15).consider(f)


def test_example_buffers_are_bounded():
    ex = ExampleFrames(examples_max=1, example_interval=0.0, image_buffer=2)
    for k in range(4):
        ex.add_image(float(k), None)
    assert [s for s, _ in ex.images] == [2.0, 3.0] and ex.examples.maxlen == 1


def test_save_writes_perception_json_and_the_examples_and_answers_with_a_summary(tmp_path):
    s, fused = _fused()
    ex = ExampleFrames(examples_max=2, example_interval=0.0, image_buffer=15)
    ex.add_image(fused[0].yolo_stamp, _image(fused[0].yolo_stamp))
    ex.consider(fused[0])
    info = ModelInfo()
    ok, message = save_perception(s, threading.RLock(), str(tmp_path), "bag", ex, info)
    assert ok, message
    with open(tmp_path / "perception.json") as f:
        doc = json.load(f)
    assert message == "%s: 3 trees; frames pcp 6, yolo {'yolov3': None, 'yolov3-tiny': 6}, fused 6" % (tmp_path / "perception.json")
    assert doc["source"] == "bag" and len(doc["examples"]) == 1
    assert os.path.isfile(tmp_path / doc["examples"][0]["file"])
    assert info.by_method["yolov3-tiny"]["layers"] > 0 and info.by_method["yolov3-tiny"]["parameters"] > 0


def test_save_refuses_without_an_output_and_names_a_write_failure(tmp_path):
    s, _ = _fused()
    ex = ExampleFrames(0, 0.0, 1)
    assert save_perception(s, threading.RLock(), "", "live", ex, ModelInfo()) == (
        False, "parameter ~node/output is empty: no folder to write perception.json to")
    (tmp_path / "file").write_text("")
    ok, message = save_perception(s, threading.RLock(), str(tmp_path / "file"), "live", ex, ModelInfo())
    assert not ok and message.startswith("writing %s failed: " % (tmp_path / "file"))


def test_model_info_of_an_unknown_model_names_the_error():
    info = ModelInfo().of(["no-such-model"])
    assert info["no-such-model"]["layers"] is None and info["no-such-model"]["info_error"]


def test_write_examples_names_each_png(tmp_path):
    drawing = dict(pcp=[], yolo=[((10.0, 10.0, 50.0, 90.0), 1.8, 0.9)], fused=[])
    written = write_examples(str(tmp_path), [dict(stamp=12.5, rgb=np.zeros((100, 100, 3), np.uint8),
                                                  drawing=drawing)])
    assert written == [dict(file="frames/fusion_000012.500.png", stamp=12.5, methods=["pcp", "yolo", "fused"])]
    assert (tmp_path / "frames" / "fusion_000012.500.png").read_bytes()[:4] == b"\x89PNG"
