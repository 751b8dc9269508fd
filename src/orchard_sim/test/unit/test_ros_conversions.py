"""Converters of the simulator node, tested without a roscore."""
import math

import numpy as np
import pytest

from orchard_sim import ros_conversions as conv
from orchard_sim.camera_model import Intrinsics

rospy = pytest.importorskip("rospy")  # ROS message modules come with Debian's python3-* packages


def rot_z(a):
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])


def test_quaternion_round_trip_through_yaw():
    for yaw in [-3.0, -1.0, 0.0, 0.5, 2.9]:
        q = conv.quaternion_from_matrix(rot_z(yaw))
        msg = conv.quaternion_msg_from_yaw(yaw)
        assert np.allclose(np.abs(q), np.abs([msg.x, msg.y, msg.z, msg.w]), atol=1e-9)
        assert conv.yaw_from_quaternion(msg) == pytest.approx(yaw)


def test_quaternion_of_optical_rotation_is_unit_and_exact():
    R = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    x, y, z, w = conv.quaternion_from_matrix(R)
    # Rebuild the matrix from the quaternion and compare.
    Rq = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                   [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                   [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    assert np.allclose(Rq, R, atol=1e-12)


def test_image_round_trip_rgb_and_depth():
    rgb = np.random.default_rng(0).integers(0, 255, (4, 6, 3), dtype=np.uint8)
    msg = conv.image_msg(rgb, "rgb8", "camera_color_optical_frame", rospy.Time(1))
    assert (msg.width, msg.height, msg.step) == (6, 4, 18)
    assert np.array_equal(conv.image_to_array(msg), rgb)
    depth = np.arange(24, dtype=np.uint16).reshape(4, 6)
    assert np.array_equal(conv.image_to_array(conv.image_msg(depth, "16UC1", "d", rospy.Time(1))), depth)


def test_image_to_array_refuses_short_data():
    msg = conv.image_msg(np.zeros((4, 6), np.uint16), "16UC1", "d", rospy.Time(1))
    msg.data = msg.data[:-2]
    with pytest.raises(ValueError, match="does not match"):
        conv.image_to_array(msg)


def test_cloud_layout_matches_pcl_xyzrgb():
    xyz = np.full((2, 3, 3), np.nan, dtype=np.float32)
    xyz[0, 1] = (0.1, -0.2, 1.5)
    rgb = np.zeros((2, 3, 3), np.uint8)
    rgb[0, 1] = (255, 128, 1)
    msg = conv.cloud_msg(xyz, rgb, "camera_depth_optical_frame", rospy.Time(2))
    assert (msg.width, msg.height, msg.point_step, msg.row_step) == (3, 2, 16, 48)
    assert [f.name for f in msg.fields] == ["x", "y", "z", "rgb"]
    assert not msg.is_dense
    raw = np.frombuffer(msg.data, dtype=np.float32).reshape(2, 3, 4)
    assert np.allclose(raw[0, 1, :3], (0.1, -0.2, 1.5))
    packed = raw[0, 1, 3:4].view(np.uint32)[0]
    assert (packed >> 16 & 255, packed >> 8 & 255, packed & 255) == (255, 128, 1)
    assert np.isnan(raw[1, 2, 0])


def test_camera_info_from_intrinsics():
    intr = Intrinsics.from_fov(640, 480, 87.0, 58.0)
    msg = conv.camera_info_msg(intr, "camera_depth_optical_frame", rospy.Time(3))
    assert msg.K[0] == pytest.approx(320.0 / math.tan(math.radians(43.5)))
    assert msg.P[2] == msg.K[2] and msg.P[6] == msg.K[5]
    assert msg.distortion_model == "plumb_bob" and len(msg.D) == 5


def test_odometry_twist_is_in_the_body_frame():
    msg = conv.odometry_msg([1, 2, 3], [0.0, 1.0, 0.0], math.pi / 2, 0.1, rospy.Time(4))
    assert msg.twist.twist.linear.x == pytest.approx(1.0)
    assert msg.twist.twist.linear.y == pytest.approx(0.0, abs=1e-12)
    assert msg.header.frame_id == "odom" and msg.child_frame_id == "base_link"


def test_transform_msg_carries_translation_and_frames():
    T = np.eye(4)
    T[:3, :3] = rot_z(0.3)
    T[:3, 3] = (1.0, 2.0, 3.0)
    msg = conv.transform_msg(T, "odom", "base_link", rospy.Time(5))
    assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "base_link")
    assert msg.transform.translation.y == 2.0
    assert conv.yaw_from_quaternion(msg.transform.rotation) == pytest.approx(0.3)
