"""Bag inspection and layout detection on small bags written here with the rosbag API (no master)."""
import json
import os
import subprocess
import sys

import cv2
import numpy as np
import pytest
import rosbag
import rospy
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import CameraInfo, CompressedImage, Image, PointCloud2
from tf2_msgs.msg import TFMessage

from orchard_bringup.playback.bag_inspection import inspect_bag
from orchard_bringup.playback.errors import PlaybackError
from orchard_bringup.playback.layout import PCP, YOLO, PlanOptions, TopicOverrides, make_plan

NODE = os.path.join(os.path.dirname(__file__), "..", "..", "nodes", "playback")


def _tf(parent, child, t):
    m = TransformStamped()
    m.header.stamp, m.header.frame_id, m.child_frame_id = t, parent, child
    m.transform.rotation.w = 1.0
    return m


def _image(frame, t, h=48, w=64, enc="rgb8"):
    m = Image(height=h, width=w, encoding=enc, step=w * (3 if enc == "rgb8" else 2))
    m.header.stamp, m.header.frame_id = t, frame
    m.data = bytes(m.step * h)
    return m


def _info(frame, t):
    m = CameraInfo(width=64, height=48)
    m.header.stamp, m.header.frame_id = t, frame
    return m


def write_bag(path, frames=3, tf=False, cloud=False, depth=True, color="raw", static=True, skip=()):
    """A realsense-ros (tf=False) or mission (tf=True) layout bag of ``frames`` tiny frames."""
    with rosbag.Bag(path, "w") as bag:
        t0 = rospy.Time(10)
        if static:
            bag.write("/tf_static", TFMessage([_tf("camera_link", "camera_color_optical_frame", t0),
                                               _tf("camera_link", "camera_depth_optical_frame", t0)]), t0)
        for k in range(frames):
            t = rospy.Time(10 + 0.1 * k)
            if tf:
                bag.write("/tf", TFMessage([_tf("map", "odom", t), _tf("odom", "base_link", t),
                                            _tf("base_link", "camera_link", t)]), t)
            topics = {}
            if color == "raw":
                topics["/camera/color/image_raw"] = _image("camera_color_optical_frame", t)
            elif color == "compressed":
                c = CompressedImage(format="rgb8; jpeg compressed bgr8")
                c.header.stamp, c.header.frame_id = t, "camera_color_optical_frame"
                c.data = cv2.imencode(".jpg", np.full((48, 64, 3), 90, np.uint8))[1].tobytes()
                topics["/camera/color/image_raw/compressed"] = c
            topics["/camera/color/camera_info"] = _info("camera_color_optical_frame", t)
            if depth:
                topics["/camera/depth/image_rect_raw"] = _image("camera_depth_optical_frame", t, enc="16UC1")
                topics["/camera/depth/camera_info"] = _info("camera_depth_optical_frame", t)
                topics["/camera/aligned_depth_to_color/image_raw"] = _image("camera_color_optical_frame", t,
                                                                            enc="16UC1")
            if cloud:
                p = PointCloud2()
                p.header.stamp, p.header.frame_id = t, "camera_depth_optical_frame"
                topics["/camera/depth/color/points"] = p
            for name, msg in topics.items():
                if name not in skip:
                    bag.write(name, msg, t)
    return path


def test_inspection_counts_topics_types_duration_and_tf(tmp_path):
    info = inspect_bag(write_bag(str(tmp_path / "m.bag"), frames=4, tf=True, cloud=True))
    assert info.topics["/camera/color/image_raw"].count == 4
    assert info.type_of("/camera/depth/color/points") == "sensor_msgs/PointCloud2"
    assert info.duration == pytest.approx(0.3)
    assert ("base_link", "camera_link") in info.tf_edges
    assert info.connected("map", "camera_color_optical_frame")
    assert info.frame_ids["/camera/color/image_raw"] == "camera_color_optical_frame"
    assert info.verified


def test_realsense_layout_without_tf_uses_depth_and_a_fixed_camera(tmp_path):
    info = inspect_bag(write_bag(str(tmp_path / "rs.bag")))
    plan = make_plan(info, PlanOptions())
    assert plan.layout == "realsense"
    assert plan.pcp_input == "depth" and plan.pcp_stream.bag_topic == "/camera/depth/image_rect_raw"
    assert not plan.use_tf and plan.fixed_camera and not plan.mapping
    assert plan.triggers == {"/camera/color/image_raw": YOLO, "/camera/depth/image_rect_raw": PCP}
    assert "/camera/depth/camera_info" in plan.play_topics and "/tf" not in plan.play_topics


def test_mission_layout_with_tf_and_cloud_maps(tmp_path):
    plan = make_plan(inspect_bag(write_bag(str(tmp_path / "m.bag"), tf=True, cloud=True)), PlanOptions())
    assert plan.layout == "mission" and plan.use_tf and plan.mapping and plan.pcp_input == "cloud"
    assert "/tf" in plan.play_topics


def test_mission_bag_with_its_own_tree_map_is_not_mapped_again(tmp_path):
    """A mission bag carries /trees/map: it is played (latched) instead of a second, mapping pass."""
    from orchard_msgs.msg import FrameTruth, TreeArray
    path = write_bag(str(tmp_path / "m.bag"), tf=True, cloud=True)
    with rosbag.Bag(path, "a") as bag:
        trees = TreeArray()
        trees.header.frame_id = "map"
        bag.write("/trees/map", trees, rospy.Time(10))
        bag.write("/sim/ground_truth/frame", FrameTruth(), rospy.Time(10))
    plan = make_plan(inspect_bag(path), PlanOptions())
    assert plan.layout == "mission" and not plan.mapping
    assert "/trees/map" in plan.play_topics and "/sim/ground_truth/frame" in plan.play_topics
    forced = make_plan(inspect_bag(path), PlanOptions(mapping="true"))
    assert forced.mapping and "/trees/map" not in forced.play_topics


def _gate(on, stamp):
    from orchard_msgs.msg import RecordingGate
    msg = RecordingGate(recording=on, tree_id=3 if on else -1)
    msg.header.stamp = rospy.Time(stamp)
    return msg


def test_mission_recording_gate_is_replayed():
    """The mission writes its recording gate into the bag: playback plays it and perception uses it."""
    import tempfile
    from orchard_bringup.playback.config import PlaybackConfig
    from orchard_bringup.playback.perception_args import perception_args
    with tempfile.TemporaryDirectory() as tmp:
        path = write_bag(os.path.join(tmp, "m.bag"), tf=True, cloud=True)
        assert not make_plan(inspect_bag(path), PlanOptions()).gate
        with rosbag.Bag(path, "a") as bag:
            bag.write("/mission/recording", _gate(True, 1), rospy.Time(1))
            bag.write("/mission/recording", _gate(False, 9), rospy.Time(9))
        plan = make_plan(inspect_bag(path), PlanOptions())
        assert plan.gate and "/mission/recording" in plan.play_topics
        args, _ = perception_args(plan, PlaybackConfig(bag=path, output=tmp), {"gate", "source"})
        assert args == ["gate:=true", "source:=bag"]


def test_an_unstamped_gate_of_an_older_bag_is_not_played_and_says_so(tmp_path):
    """A std_msgs/Bool gate has only its arrival time: not played, every frame counts, a warning."""
    from std_msgs.msg import Bool
    path = write_bag(str(tmp_path / "old.bag"), tf=True, cloud=True)
    with rosbag.Bag(path, "a") as bag:
        bag.write("/mission/recording", Bool(True), rospy.Time(1))
    plan = make_plan(inspect_bag(path), PlanOptions())
    assert not plan.gate and "/mission/recording" not in plan.play_topics
    assert any("std_msgs/Bool" in w and "every frame counts" in w for w in plan.warnings), plan.warnings


def test_use_tf_false_on_a_tf_bag_fixes_the_camera_and_drops_tf(tmp_path):
    info = inspect_bag(write_bag(str(tmp_path / "m.bag"), tf=True, cloud=True))
    plan = make_plan(info, PlanOptions(use_tf="false"))
    assert plan.fixed_camera and not plan.mapping and "/tf" not in plan.play_topics
    assert any("use_tf false" in w for w in plan.warnings)


def test_compressed_colour_is_played_and_decoded_to_the_raw_topic(tmp_path):
    plan = make_plan(inspect_bag(write_bag(str(tmp_path / "c.bag"), color="compressed")), PlanOptions())
    assert plan.color.compressed and plan.color.bag_topic == "/camera/color/image_raw/compressed"
    assert plan.decode() == {"/camera/color/image_raw/compressed": "/camera/color/image_raw"}


def test_renamed_topics_are_published_under_the_realsense_names(tmp_path):
    bag = str(tmp_path / "r.bag")
    with rosbag.Bag(bag, "w") as b:
        for k in range(2):
            t = rospy.Time(1 + k)
            b.write("/rgb", _image("camera_color_optical_frame", t), t)
            b.write("/cloud", PointCloud2(), t)
    plan = make_plan(inspect_bag(bag), PlanOptions(topics=TopicOverrides(color="/rgb", points="/cloud")))
    assert plan.redirects == {"/rgb": "/camera/color/image_raw", "/cloud": "/camera/depth/color/points"}


def test_missing_topics_are_all_named(tmp_path):
    bag = write_bag(str(tmp_path / "x.bag"), color="none",
                    skip=("/camera/depth/camera_info", "/camera/aligned_depth_to_color/image_raw"))
    with pytest.raises(PlaybackError) as err:
        make_plan(inspect_bag(bag), PlanOptions())
    text = str(err.value)
    assert "/camera/color/image_raw (or /camera/color/image_raw/compressed)" in text
    assert "/camera/depth/camera_info or /camera/aligned_depth_to_color/image_raw or a point cloud " \
        "/camera/depth/color/points" in text


ALIGNED_ONLY = ("/camera/depth/image_rect_raw", "/camera/depth/camera_info")


def test_an_aligned_depth_recording_feeds_pcp_the_aligned_depth_and_the_colour_intrinsics(tmp_path):
    """realsense-ros' rs_aligned_depth.launch: colour, aligned depth, their camera_info, no raw depth."""
    plan = make_plan(inspect_bag(write_bag(str(tmp_path / "rs.bag"), skip=ALIGNED_ONLY)), PlanOptions())
    aligned = "/camera/aligned_depth_to_color/image_raw"
    assert plan.pcp_input == "aligned" and plan.pcp_stream.bag_topic == aligned
    assert plan.consumers[aligned] == {PCP, YOLO}
    assert plan.consumers["/camera/color/camera_info"] == {PCP, YOLO}
    assert plan.triggers == {"/camera/color/image_raw": YOLO, aligned: PCP}
    from orchard_bringup.playback.config import PlaybackConfig
    from orchard_bringup.playback.perception_args import perception_args
    args, _ = perception_args(plan, PlaybackConfig(), {"pcp_input", "camera", "pcp_depth"})
    assert "pcp_input:=aligned" in args and not any(a.startswith("pcp_depth") for a in args)


def test_pcp_input_depth_forced_on_an_aligned_recording_names_the_raw_depth(tmp_path):
    with pytest.raises(PlaybackError, match="depth input for PCP: /camera/depth/image_rect_raw .*"
                                            "/camera/depth/camera_info\n"):
        make_plan(inspect_bag(write_bag(str(tmp_path / "rs.bag"), skip=ALIGNED_ONLY)), PlanOptions(pcp_input="depth"))


def test_mission_layout_forced_on_a_bag_without_tf_names_tf(tmp_path):
    with pytest.raises(PlaybackError, match="/tf"):
        make_plan(inspect_bag(write_bag(str(tmp_path / "x.bag"))), PlanOptions(layout="mission"))


def test_mapping_true_without_cloud_is_refused(tmp_path):
    with pytest.raises(PlaybackError, match="mapping true needs a point cloud"):
        make_plan(inspect_bag(write_bag(str(tmp_path / "x.bag"), tf=True)), PlanOptions(mapping="true"))


def test_wrong_type_is_named(tmp_path):
    bag = str(tmp_path / "w.bag")
    with rosbag.Bag(bag, "w") as b:
        b.write("/camera/color/image_raw", _info("f", rospy.Time(1)), rospy.Time(1))
    with pytest.raises(PlaybackError, match="sensor_msgs/CameraInfo, expected sensor_msgs/Image"):
        make_plan(inspect_bag(bag), PlanOptions())


def _cut(src, dst, keep):
    with open(src, "rb") as f:
        data = f.read()
    with open(dst, "wb") as f:
        f.write(data[:int(len(data) * keep)])
    return dst


def test_truncated_bag_is_named_with_the_reindex_hint(tmp_path):
    full = write_bag(str(tmp_path / "full.bag"), frames=6)
    with pytest.raises(PlaybackError) as err:
        inspect_bag(_cut(full, str(tmp_path / "cut.bag"), 0.6))
    assert "cut.bag" in str(err.value) and "rosbag reindex" in str(err.value)


def test_unindexed_bag_is_named_and_reindex_repairs_it(tmp_path):
    """A bag whose recorder died: chunks on disk, no index at the end (what `rosbag reindex` fixes)."""
    full = write_bag(str(tmp_path / "full.bag"), frames=6)
    info = rosbag.Bag(full)
    index_pos = info._index_data_pos
    info.close()
    cut = _cut(full, str(tmp_path / "rec.bag"), index_pos / os.path.getsize(full))
    with pytest.raises(PlaybackError) as err:
        inspect_bag(cut)
    assert "unindexed" in str(err.value) and "rosbag reindex %s" % cut in str(err.value)
    subprocess.run(["rosbag", "reindex", "-q", cut], check=True, capture_output=True)
    assert inspect_bag(cut).topics["/camera/color/image_raw"].count == 6


def test_missing_and_empty_files(tmp_path):
    with pytest.raises(PlaybackError, match="does not exist"):
        inspect_bag(str(tmp_path / "none.bag"))
    (tmp_path / "empty.bag").write_bytes(b"")
    with pytest.raises(PlaybackError, match="empty"):
        inspect_bag(str(tmp_path / "empty.bag"))
    (tmp_path / "junk.bag").write_bytes(b"not a bag at all" * 10)
    with pytest.raises(PlaybackError):
        inspect_bag(str(tmp_path / "junk.bag"))


def _node(*args, env_extra=None):
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:1")   # no master: nothing else may start
    return subprocess.run([sys.executable, NODE] + list(args), capture_output=True, text=True, env=env,
                          timeout=60)


def test_node_refuses_a_bad_bag_with_status_2_and_writes_nothing(tmp_path):
    full = write_bag(str(tmp_path / "full.bag"), frames=6)
    out = tmp_path / "out"
    r = _node("--bag", _cut(full, str(tmp_path / "cut.bag"), 0.5), "--output", str(out))
    assert r.returncode == 2
    assert "rosbag reindex" in r.stderr
    assert not out.exists()


def test_node_inspect_prints_the_plan(tmp_path):
    r = _node("--bag", write_bag(str(tmp_path / "rs.bag")), "--inspect")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout[r.stdout.index("{"):])
    assert doc["plan"]["layout"] == "realsense" and doc["plan"]["pcp_input"] == "depth"
    assert doc["inspection"]["topics"]["/camera/color/image_raw"]["count"] == 3


def test_node_help():
    r = _node("--help")
    assert r.returncode == 0 and "--bag" in r.stdout
