"""The ROS-free parts of playback: stepping schedule, fixed camera pose, decompression, config."""
import collections
import math
import os
import struct
from dataclasses import asdict

import cv2
import numpy as np
import pytest
import yaml

from orchard_bringup.playback.camera_pose import OPTICAL_ROTATION, fixed_camera_transform
from orchard_bringup.playback.config import PlaybackConfig
from orchard_bringup.playback.decompress import DecodeError, decode
from orchard_bringup.playback.errors import PlaybackError
from orchard_bringup.playback.frame_log import FrameLog, clear_stale_results, write_json_atomic
from orchard_bringup.playback.perception_args import perception_args
from orchard_bringup.playback.live_answers import read_live_answers
from orchard_bringup.playback.stepping import Publish, Settle, Wait, answered_only, schedule

YAML = os.path.join(os.path.dirname(__file__), "..", "..", "config", "playback.yaml")

CONSUMERS = {"info": {"pcp"}, "depth": {"pcp"}, "color": {"yolo"}, "aligned": {"yolo"}}
TRIGGERS = {"depth": "pcp", "color": "yolo"}


def run(topics):
    return [(type(a).__name__, getattr(a, "item", None) or getattr(a, "detector", None))
            for a in schedule(topics, CONSUMERS, TRIGGERS, topic_of=lambda t: t)]


def test_schedule_waits_for_a_detector_before_its_next_input():
    actions = run(["info", "depth", "aligned", "color", "tf", "info", "depth", "aligned", "color"])
    assert actions == [
        ("Publish", "info"), ("Settle", "pcp"), ("Publish", "depth"),      # info before the first depth
        ("Publish", "aligned"), ("Settle", "yolo"), ("Publish", "color"),   # both detectors work together
        ("Publish", "tf"),                                                   # tf needs no wait
        ("Wait", "pcp"), ("Publish", "info"), ("Settle", "pcp"), ("Publish", "depth"),
        ("Wait", "yolo"), ("Publish", "aligned"), ("Settle", "yolo"), ("Publish", "color"),
        ("Wait", "pcp"), ("Wait", "yolo")]


def test_schedule_trigger_only_topic_waits_for_the_previous_frame():
    actions = run(["color", "color", "color"])
    assert actions == [("Publish", "color"), ("Wait", "yolo"), ("Publish", "color"), ("Wait", "yolo"),
                       ("Publish", "color"), ("Wait", "yolo")]


def test_schedule_marks_triggers():
    triggers = [a.trigger for a in schedule(["info", "depth"], CONSUMERS, TRIGGERS, topic_of=lambda t: t)
                if isinstance(a, Publish)]
    assert triggers == [None, "pcp"]


def test_answered_only_leaves_out_the_frames_a_live_detector_skipped():
    items = [("info", 1), ("depth", 1), ("color", 1), ("depth", 2), ("color", 2), ("depth", 3), ("color", 3)]
    tally = collections.Counter()
    kept = list(answered_only(items, TRIGGERS, dict(pcp={1, 3}), topic_of=lambda it: it[0],
                              stamp_ns_of=lambda it: it[1], tally=tally))
    # PCP skipped frame 2 live; YOLO (not in ``answered``) gets every frame; non-trigger inputs pass
    assert kept == [("info", 1), ("depth", 1), ("color", 1), ("color", 2), ("depth", 3), ("color", 3)]
    assert tally == {("pcp", "given"): 2, ("pcp", "left_out"): 1}


class _Stamp:
    def __init__(self, ns):
        self.ns = ns

    def to_nsec(self):
        return self.ns


class _FakeBag:
    """rosbag.Bag's read_messages over (topic, stamp ns) pairs."""
    def __init__(self, messages):
        self.messages = messages

    def read_messages(self, topics):
        for topic, ns in self.messages:
            if topic in topics:
                msg = type("Msg", (), {})()
                msg.header = type("Header", (), {})()
                msg.header.stamp = _Stamp(ns)
                yield topic, msg, None


def test_read_live_answers_collects_stamps_per_detector_and_names_a_missing_topic():
    bag = _FakeBag([("/pcp/detections", 5), ("/yolo/detections", 5), ("/yolo/detections", 7), ("/odom", 9)])
    topics = {"/pcp/detections": 1, "/yolo/detections": 2, "/odom": 1}
    assert read_live_answers(bag, topics, {"pcp", "yolo"}) == dict(pcp={5}, yolo={5, 7})
    with pytest.raises(PlaybackError, match="no /pcp/detections"):
        read_live_answers(bag, {"/yolo/detections": 2}, {"pcp", "yolo"})


def test_fixed_camera_pose_pitch_down_is_a_positive_rotation_about_y():
    t, q = fixed_camera_transform(30.0, 1.5)
    assert t == (0.0, 0.0, 1.5)
    assert q == pytest.approx((0.0, math.sin(math.radians(15)), 0.0, math.cos(math.radians(15))))
    # camera x axis (forward) after the rotation points below the horizon
    x, y, z, w = q
    fz = 2 * (x * z - w * y)
    assert fz < 0
    with pytest.raises(ValueError, match="camera_pitch"):
        fixed_camera_transform(120.0, 1.0)
    assert np.linalg.norm(OPTICAL_ROTATION) == pytest.approx(1.0)


def test_decode_jpeg_colour_and_16bit_compressed_depth():
    rgb = np.zeros((24, 32, 3), np.uint8)
    rgb[:, :16] = (0, 0, 255)   # red in BGR
    img, enc = decode("rgb8; jpeg compressed bgr8", cv2.imencode(".jpg", rgb)[1].tobytes())
    assert enc == "bgr8" and img.shape == (24, 32, 3) and img[5, 5, 2] > 200
    depth = (np.arange(24 * 32, dtype=np.uint16).reshape(24, 32) * 3)
    payload = struct.pack("<iff", 0, 0.0, 0.0) + cv2.imencode(".png", depth)[1].tobytes()
    d, enc = decode("16UC1; compressedDepth png", payload)
    assert enc == "16UC1" and np.array_equal(d, depth)


def test_decode_32f_compressed_depth_inverts_the_quantisation():
    qa, qb = 100.0, 1.0
    inv = np.array([[0, 101, 51]], np.uint16)       # 0 invalid; 1 m; 2 m
    payload = struct.pack("<iff", 0, qa, qb) + cv2.imencode(".png", inv)[1].tobytes()
    d, enc = decode("32FC1; compressedDepth png", payload)
    assert enc == "32FC1" and d[0].tolist() == pytest.approx([0.0, 1.0, 2.0])


def test_decode_garbage_is_a_decode_error():
    with pytest.raises(DecodeError):
        decode("jpeg", b"nope")
    with pytest.raises(DecodeError):
        decode("16UC1; compressedDepth", b"short")


def test_yaml_defaults_equal_the_dataclass():
    with open(YAML) as f:
        doc = yaml.safe_load(f)
    defaults = asdict(PlaybackConfig())
    defaults.pop("bag"), defaults.pop("output")
    assert doc == defaults


def test_config_names_bad_values():
    with pytest.raises(PlaybackError, match="layout"):
        PlaybackConfig.from_dict(dict(bag="b", output="o", layout="kinect"))
    with pytest.raises(PlaybackError, match="camera_pitch"):
        PlaybackConfig.from_dict(dict(bag="b", output="o", camera_pitch=95))
    with pytest.raises(PlaybackError, match="unknown parameter 'speed'.*known: .*bag, camera"):
        PlaybackConfig.from_dict(dict(bag="b", output="o", speed=2))
    with pytest.raises(PlaybackError, match="unknown parameter 'topics/colour'.*known: aligned_depth, color"):
        PlaybackConfig.from_dict(dict(bag="b", output="o", topics=dict(colour="/rgb")))
    with pytest.raises(PlaybackError, match="bag is empty"):
        PlaybackConfig.from_dict(dict(output="o"))
    with pytest.raises(PlaybackError, match="season is 'winter'"):
        PlaybackConfig.from_dict(dict(bag="b", output="o", season="winter"))
    with pytest.raises(PlaybackError, match="frames is 'some'"):
        PlaybackConfig.from_dict(dict(bag="b", output="o", frames="some"))
    with pytest.raises(PlaybackError, match="frames answered needs step true"):
        PlaybackConfig.from_dict(dict(bag="b", output="o", frames="answered", step="false"))
    cfg = PlaybackConfig.from_dict(dict(bag="b", output="o", step="false", topics=dict(color="/rgb")))
    assert cfg.step is False and cfg.topics.color == "/rgb"


def test_perception_args_only_pass_declared_args():
    class Plan:
        pcp_input = "depth"
        pcp_stream = type("S", (), {"raw_topic": "/camera/depth/image_rect_raw"})
    cfg = PlaybackConfig(bag="b", output="/tmp/o")
    args, undeclared = perception_args(Plan, cfg, {"camera", "pcp_input", "season", "yolo_model"}, yolo_model="yolov3")
    assert args == ["camera:=camera", "pcp_input:=depth", "season:=leafy", "yolo_model:=yolov3"]
    assert "output" in undeclared


def test_perception_args_pass_the_pcp_overlay_and_trunk_views_when_asked():
    class Plan:
        pcp_input = "depth"
        pcp_stream = type("S", (), {"raw_topic": "/camera/depth/image_rect_raw"})
    declared = {"pcp_input", "pcp_overlay", "pcp_trunk_views"}
    args, _ = perception_args(Plan, PlaybackConfig(bag="b", output="/tmp/o"), declared)
    assert args == ["pcp_input:=depth"]                  # the season's overlay, no stem views
    cfg = PlaybackConfig.from_dict(dict(bag="b", output="o", pcp_overlay="/x/pcp_trunks.yaml", pcp_trunk_views="true"))
    args, _ = perception_args(Plan, cfg, declared)
    assert args == ["pcp_input:=depth", "pcp_overlay:=/x/pcp_trunks.yaml", "pcp_trunk_views:=true"]


def test_frame_log_digest_and_atomic_write(tmp_path):
    a, b = FrameLog(), FrameLog()
    for log in (a, b):
        log.add("pcp", 1.0, [{"height": 2.0}])
        log.add("yolo", 1.0, [])
    assert a.digest() == b.digest()
    b.add("yolo", 1.1, [{"height": 1.0}])
    assert a.digest() != b.digest()
    assert b.counts()["yolo"] == dict(frames=2, detections=1, missed=0)
    write_json_atomic(str(tmp_path / "playback.json"), a.as_dict())
    (tmp_path / "report.json").write_text("{}")
    assert sorted(clear_stale_results(str(tmp_path))) == ["playback.json", "report.json"]
    assert os.listdir(tmp_path) == []


def test_frame_order_puts_a_frame_after_its_inputs_of_the_same_stamp():
    from orchard_bringup.playback.stepping import frame_order
    # (topic, stamp, bag time): the recorder wrote colour before its camera_info and aligned depth
    items = [("color", 1.0, 1.00), ("info", 1.0, 1.01), ("aligned", 1.0, 1.02),
             ("color", 2.0, 2.00), ("info", 2.0, 2.01), ("aligned", 2.0, 2.02)]
    out = list(frame_order(items, stamp_of=lambda i: i[1], is_trigger=lambda i: i[0] == "color",
                           bag_time_of=lambda i: i[2], window=0.5))
    assert [(i[0], i[1]) for i in out] == [("info", 1.0), ("aligned", 1.0), ("color", 1.0),
                                           ("info", 2.0), ("aligned", 2.0), ("color", 2.0)]
