"""transforms and messages: tf's conversions, a zero quaternion refused, one TreeArray reader."""
import math

import numpy as np
import pytest

from orchard_plumbing import transforms

rospy = pytest.importorskip("rospy")  # message modules come with Debian's python3-* packages
from orchard_plumbing import messages  # noqa: E402


def rot_z(a):
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])


def test_quaternion_round_trip_through_yaw():
    for yaw in [-3.0, -1.0, 0.0, 0.5, 2.9]:
        q = transforms.quaternion_from_matrix(rot_z(yaw))
        msg = messages.quaternion_msg_from_yaw(yaw)
        assert np.allclose(np.abs(q), np.abs([msg.x, msg.y, msg.z, msg.w]), atol=1e-9)
        assert messages.yaw_of(msg) == pytest.approx(yaw)


def test_quaternion_of_the_optical_rotation_rebuilds_it():
    R = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    q = transforms.quaternion_from_matrix(R)
    assert q[3] >= 0 and np.linalg.norm(q) == pytest.approx(1.0)
    np.testing.assert_allclose(transforms.matrix_from_quaternion((0, 0, 0), q)[:3, :3], R, atol=1e-12)


def test_matrix_from_quaternion_normalises_and_refuses_what_is_no_rotation():
    T = transforms.matrix_from_quaternion((1, 2, 3), (0, 0, 0, 2.0))
    np.testing.assert_allclose(T, [[1, 0, 0, 1], [0, 1, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]])
    for bad in [(0, 0, 0, 0), (float("nan"), 0, 0, 1), (0, 0, 1)]:
        with pytest.raises(ValueError, match="not a rotation"):
            transforms.matrix_from_quaternion((0, 0, 0), bad)
    with pytest.raises(ValueError, match="translation"):
        transforms.matrix_from_quaternion((float("inf"), 0, 0), (0, 0, 0, 1))
    with pytest.raises(ValueError, match="not a rotation"):
        transforms.yaw_from_quaternion((0, 0, 0, 0))


def test_invert_and_to_frame():
    T = transforms.transform(rot_z(0.7), (1.0, -2.0, 0.5))
    np.testing.assert_allclose(transforms.invert(T) @ T, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(transforms.to_frame(T, (0, 0, 0)), (1.0, -2.0, 0.5))
    assert np.isnan(transforms.to_frame(None, (0, 0, 0))).all()
    assert np.isnan(transforms.to_frame(T, (np.nan, 0, 0))).all()


def test_transform_msg_round_trip():
    T = transforms.transform(rot_z(0.3), (1.0, 2.0, 3.0))
    msg = messages.transform_msg(T, "odom", "base_link", rospy.Time(5))
    assert (msg.header.frame_id, msg.child_frame_id, msg.header.stamp) == ("odom", "base_link", rospy.Time(5))
    assert messages.yaw_of(msg.transform.rotation) == pytest.approx(0.3)
    np.testing.assert_allclose(messages.matrix_from_transform_msg(msg.transform), T, atol=1e-12)


def test_tree_array_round_trip_leaves_out_trees_without_a_position():
    truth = [messages.TreeRecord(id=3, row=1, x=1.0, y=2.0, z=0.1, height=2.5, trunk_diameter=0.1,
                                 crown_width=1.2),
             messages.TreeRecord(id=4, row=1, x=float("nan"), y=2.0, z=0.0, height=2.0, trunk_diameter=0.1,
                                 crown_width=1.0)]
    msg = messages.tree_array_msg(truth, rospy.Time(1), "map")
    assert msg.header.frame_id == "map" and len(msg.trees) == 2 and msg.trees[0].n_views == 0
    trees = messages.trees_from_msg(msg)
    assert trees == [messages.TreeRecord(id=3, row=1, x=1.0, y=2.0, z=0.1, height=2.5, trunk_diameter=0.1,
                                         crown_width=1.2)]
    again = messages.trees_from_msg(messages.tree_array_msg(trees, rospy.Time(1)))
    assert again == trees
