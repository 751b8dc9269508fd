"""Converters of the simulator node, tested without a roscore."""
import math

import numpy as np
import pytest

from orchard_sim import ros_conversions as conv

rospy = pytest.importorskip("rospy")  # ROS message modules come with Debian's python3-* packages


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


def test_odometry_twist_is_in_the_body_frame():
    msg = conv.odometry_msg([1, 2, 3], [0.0, 1.0, 0.0], math.pi / 2, 0.1, rospy.Time(4))
    assert msg.twist.twist.linear.x == pytest.approx(1.0)
    assert msg.twist.twist.linear.y == pytest.approx(0.0, abs=1e-12)
    assert msg.header.frame_id == "odom" and msg.child_frame_id == "base_link"


def test_truth_trees_reach_tree_array_with_their_ground_height():
    from orchard_plumbing import messages
    from orchard_sim.orchard import generate_world
    world = generate_world()
    msg = messages.tree_array_msg(conv.truth_records(world.trees), rospy.Time(0))
    assert [t.id for t in msg.trees] == [t.id for t in world.trees]
    assert msg.trees[0].position.z == world.trees[0].z_ground and msg.trees[0].n_views == 0
