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


class _Space:
    """OutputSpace's interface with a free space the test sets."""
    def __init__(self):
        self.full = False

    def check(self):
        return "the output disk is full: 1.0 MB free" if self.full else None

    check_now = check


def _frames(rec, n):
    from sensor_msgs.msg import Image
    for k in range(n):
        img = Image(height=1, width=1, encoding="mono8", step=1, data=b"\x00")
        img.header.stamp = rospy.Time(10 + k)
        rec._cb(img, "/camera/color/image_raw")


def _counts(path):
    with rosbag.Bag(path) as bag:
        return {t: i.message_count for t, i in bag.get_type_and_topic_info().topics.items()}


def test_a_full_disk_halts_the_recording_and_closes_the_bag_whole_at_once(tmp_path, monkeypatch):
    rospy.rostime.set_rostime_initialized(True)
    space = _Space()
    rec = BagRecorder(str(tmp_path / "mission.bag"), space=space)
    monkeypatch.setattr(rec, "start", lambda: None)
    rec.set_recording(True)
    _frames(rec, 3)
    space.full = True
    _frames(rec, 2)                                 # the first of these sees the full disk
    halt = rec.halted()
    assert halt["reason"] == "the output disk is full: 1.0 MB free" and halt["messages"] == 4   # gate + 3 frames
    assert (tmp_path / "mission.bag").exists() and not (tmp_path / "mission.bag.active").exists()
    assert halt["bag"] == "%s closed with 4 messages" % (tmp_path / "mission.bag")
    assert _counts(str(tmp_path / "mission.bag"))["/camera/color/image_raw"] == 3   # readable, whole
    space.full = False                              # room again: the recording stays halted
    rec.set_recording(False)
    rec.set_recording(True)
    _frames(rec, 2)
    assert rec.close() == str(tmp_path / "mission.bag")
    assert _counts(rec.path)["/camera/color/image_raw"] == 3


def test_no_hover_starts_recording_on_a_full_disk(tmp_path, monkeypatch):
    rospy.rostime.set_rostime_initialized(True)
    space = _Space()
    space.full = True
    rec = BagRecorder(str(tmp_path / "mission.bag"), space=space)
    monkeypatch.setattr(rec, "start", lambda: None)
    rec.set_recording(True)
    _frames(rec, 2)
    assert rec.halted()["bag"] == "no bag had been opened"
    assert rec.close() is None and not list(tmp_path.iterdir())


def test_a_write_that_fails_for_want_of_space_halts_the_recording(tmp_path, monkeypatch):
    import errno
    rospy.rostime.set_rostime_initialized(True)
    rec = BagRecorder(str(tmp_path / "mission.bag"))
    monkeypatch.setattr(rec, "start", lambda: None)
    rec.set_recording(True)
    _frames(rec, 2)

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(rec.bag, "write", full)
    _frames(rec, 1)
    halt = rec.halted()
    assert halt["reason"].startswith("writing %s.active failed: no space left on the device" % rec.path)
    assert _counts(rec.path)["/camera/color/image_raw"] == 2


def test_one_bad_message_is_not_a_halt(tmp_path, monkeypatch):
    rospy.rostime.set_rostime_initialized(True)
    rec = BagRecorder(str(tmp_path / "mission.bag"))
    monkeypatch.setattr(rec, "start", lambda: None)
    rec.set_recording(True)
    rec._cb(object(), "/camera/color/image_raw")   # not a message: rosbag refuses it
    _frames(rec, 1)
    assert rec.halted() is None
    assert _counts(rec.close())["/camera/color/image_raw"] == 1
