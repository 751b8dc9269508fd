"""wait_for_transform: returns at once when the transform is there or tf is past the stamp, and
waits for a late transform instead of a fixed time."""
import threading
import time

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped

from orchard_yolo.tf_wait import tf_caught_up, wait_for_transform


def transform(t, parent="map", child="cam"):
    m = TransformStamped()
    m.header.stamp = rospy.Time.from_sec(t)
    m.header.frame_id, m.child_frame_id = parent, child
    m.transform.rotation.w = 1.0
    return m


def buffer_with(*stamps):
    b = tf2_ros.Buffer(cache_time=rospy.Duration(100.0), debug=False)
    for t in stamps:
        b.set_transform(transform(t), "test")
    return b


def test_a_transform_between_two_stamps_is_there_at_once():
    b = buffer_with(1.0, 2.0)
    start = time.monotonic()
    assert wait_for_transform(b, "cam", "map", rospy.Time.from_sec(1.5), timeout=5.0)
    assert time.monotonic() - start < 1.0


def test_tf_past_the_stamp_without_it_ends_the_wait():
    b = buffer_with(5.0)                      # one sample: nothing to interpolate at 3.0
    assert tf_caught_up(b, "cam", "map", rospy.Time.from_sec(3.0))
    assert not wait_for_transform(b, "cam", "map", rospy.Time.from_sec(3.0), timeout=5.0)


def test_a_late_transform_is_waited_for():
    b = buffer_with(1.0, 2.0)
    stamp = rospy.Time.from_sec(2.5)
    assert not tf_caught_up(b, "cam", "map", stamp)
    threading.Timer(0.2, lambda: b.set_transform(transform(3.0), "test")).start()
    assert wait_for_transform(b, "cam", "map", stamp, timeout=30.0)


def test_an_unknown_frame_waits_until_the_timeout():
    b = buffer_with(1.0, 2.0)
    assert not wait_for_transform(b, "other", "map", rospy.Time.from_sec(1.5), timeout=0.05)
