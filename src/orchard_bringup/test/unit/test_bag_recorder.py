"""The mission's bag recorder: compression as configured, the stamped gate written at each switch."""
import pytest
import rosbag
import rospy

from orchard_bringup.mission.ros_io.bag_recorder import BagRecorder, gate_message
from orchard_bringup.recording_gate import GATE_TOPIC


def test_the_bag_has_the_chosen_compression_and_each_gate_switch(tmp_path, monkeypatch):
    rospy.rostime.set_rostime_initialized(True)       # wall time: no master in a unit test
    rec = BagRecorder(str(tmp_path / "mission.bag"), compression="lz4")
    monkeypatch.setattr(rec, "start", lambda: None)   # no subscriptions without a master
    rec.set_recording(True, gate=gate_message(True, 4))
    rec.set_recording(False)
    path = rec.close()
    assert path == str(tmp_path / "mission.bag") and not (tmp_path / "mission.bag.active").exists()
    with rosbag.Bag(path) as bag:
        assert bag.get_compression_info().compression == "lz4"
        gates = [m for _, m, _ in bag.read_messages(topics=[GATE_TOPIC])]
    assert [g.recording for g in gates] == [True, False]
    assert gates[0].tree_id == 4 and gates[1].tree_id == -1
    assert 0 < gates[0].header.stamp.to_sec() <= gates[1].header.stamp.to_sec()


def test_an_unknown_compression_is_refused_by_name():
    with pytest.raises(ValueError, match="bag_compression 'zip'"):
        BagRecorder("/tmp/never.bag", compression="zip")


def test_live_detections_are_kept_after_the_gate_closes_camera_frames_are_not(tmp_path, monkeypatch):
    from orchard_msgs.msg import TreeDetectionArray
    from sensor_msgs.msg import Image
    rospy.rostime.set_rostime_initialized(True)
    rec = BagRecorder(str(tmp_path / "mission.bag"))
    monkeypatch.setattr(rec, "start", lambda: None)
    rec.set_recording(True)
    rec.set_recording(False, tail=0.0)
    late = TreeDetectionArray()
    late.header.stamp = rospy.Time(12, 5)          # a hover frame answered after the gate closed
    rec._cb(late, "/yolo/detections")
    rec._cb(Image(), "/camera/color/image_raw")
    with rosbag.Bag(rec.close()) as bag:
        counts = {t: i.message_count for t, i in bag.get_type_and_topic_info().topics.items()}
        stamps = [m.header.stamp for _, m, _ in bag.read_messages(topics=["/yolo/detections"])]
    assert counts.get("/yolo/detections") == 1 and "/camera/color/image_raw" not in counts
    assert stamps == [rospy.Time(12, 5)]


def test_the_last_second_of_tf_before_a_hover_is_written_when_it_starts(tmp_path, monkeypatch):
    from tf2_msgs.msg import TFMessage
    from sensor_msgs.msg import Image
    rospy.rostime.set_rostime_initialized(True)
    rec = BagRecorder(str(tmp_path / "mission.bag"))
    monkeypatch.setattr(rec, "start", lambda: None)
    now = [100.0]
    monkeypatch.setattr(rospy.Time, "now", staticmethod(lambda: rospy.Time.from_sec(now[0])))
    for t in (98.0, 99.5, 99.9):            # 98.0 is older than the pre-roll second
        now[0] = t
        rec._cb(TFMessage(), "/tf")
        rec._cb(Image(), "/camera/color/image_raw")   # frames are never pre-rolled
    now[0] = 100.0
    rec.set_recording(True)
    rec.set_recording(False, tail=0.0)
    with rosbag.Bag(rec.close()) as bag:
        counts = {t: i.message_count for t, i in bag.get_type_and_topic_info().topics.items()}
    assert counts.get("/tf") == 2 and "/camera/color/image_raw" not in counts
