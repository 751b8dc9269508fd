"""numpy <-> ROS message conversions for the simulator's node (the only ROS-aware module here).

Everything is a pure function of its arguments (no rospy, no master), so it is unit-tested
without a roscore. Image encodings, point layout and frames follow realsense-ros.
"""
import math

import numpy as np
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from nav_msgs.msg import Odometry
from orchard_plumbing import messages
from orchard_plumbing.images import image_msg, image_to_array  # noqa: F401  (the node's conversions)
from orchard_msgs.msg import FrameTruth, TreeBox
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray


_CLOUD_FIELDS = [PointField("x", 0, PointField.FLOAT32, 1), PointField("y", 4, PointField.FLOAT32, 1),
                 PointField("z", 8, PointField.FLOAT32, 1), PointField("rgb", 12, PointField.FLOAT32, 1)]
_CLOUD_DTYPE = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgb", "<u4")])


def cloud_msg(xyz, rgb, frame_id, stamp):
    """Organized PointCloud2 (x, y, z, rgb packed as float32 like PCL) from (H, W, 3) arrays.

    Invalid points are NaN in xyz, as realsense-ros publishes with ordered clouds.
    """
    from .depth_noise import pack_cloud
    return packed_cloud_msg(pack_cloud(xyz, rgb), frame_id, stamp)


def packed_cloud_msg(points, frame_id, stamp):
    """Organized PointCloud2 from (H, W, 4) float32 points in its x y z rgb layout
    (depth_noise.pack_cloud; the simulator's frames carry them ready)."""
    points = np.ascontiguousarray(points, dtype=np.float32)
    h, w = points.shape[:2]
    msg = PointCloud2()
    msg.header = Header(stamp=stamp, frame_id=frame_id)
    msg.height, msg.width = h, w
    msg.fields = _CLOUD_FIELDS
    msg.is_bigendian = False
    msg.point_step = _CLOUD_DTYPE.itemsize
    msg.row_step = msg.point_step * w
    msg.is_dense = bool(np.isfinite(points[..., 2]).all())   # an invalid point is NaN in x, y and z
    msg.data = points.tobytes()
    return msg


def odometry_msg(position, velocity, yaw, yaw_rate, stamp, frame_id="odom", child_frame_id="base_link"):
    """nav_msgs/Odometry; twist in the child frame as REP-105 asks."""
    msg = Odometry()
    msg.header = Header(stamp=stamp, frame_id=frame_id)
    msg.child_frame_id = child_frame_id
    msg.pose.pose = Pose(Point(*position), messages.quaternion_msg_from_yaw(yaw))
    c, s = math.cos(yaw), math.sin(yaw)
    vx, vy, vz = velocity
    msg.twist.twist.linear = Vector3(c * vx + s * vy, -s * vx + c * vy, vz)
    msg.twist.twist.angular = Vector3(0.0, 0.0, yaw_rate)
    return msg


def truth_records(trees):
    """TreeRecords of the world's TreeTruth objects (stem at ground level; truth: no views, sigma 0),
    for orchard_plumbing.messages.tree_array_msg."""
    return [messages.TreeRecord(id=t.id, row=t.row, x=t.x, y=t.y, z=t.z_ground, height=t.height,
                                trunk_diameter=t.trunk_diameter, crown_width=t.crown_width) for t in trees]


def tree_markers_msg(trees, stamp, frame_id="map", ns="ground_truth"):
    """Cylinders (crown width x height) and id labels for rviz."""
    markers = MarkerArray()
    for t in trees:
        body = Marker(header=Header(stamp=stamp, frame_id=frame_id), ns=ns, id=2 * t.id,
                      type=Marker.CYLINDER, action=Marker.ADD)
        body.pose = Pose(Point(t.x, t.y, t.z_ground + t.height / 2.0), Quaternion(0, 0, 0, 1))
        body.scale = Vector3(t.crown_width, t.crown_width, t.height)
        body.color = ColorRGBA(0.2, 0.7, 0.2, 0.4)
        label = Marker(header=Header(stamp=stamp, frame_id=frame_id), ns=ns + "_ids", id=2 * t.id + 1,
                       type=Marker.TEXT_VIEW_FACING, action=Marker.ADD, text="tree %d (row %d)" % (t.id, t.row))
        label.pose = Pose(Point(t.x, t.y, t.z_ground + t.height + 0.3), Quaternion(0, 0, 0, 1))
        label.scale.z = 0.3
        label.color = ColorRGBA(1.0, 1.0, 1.0, 1.0)
        markers.markers += [body, label]
    return markers


def frame_truth_msg(boxes, stamp, frame_id):
    """orchard_msgs/FrameTruth from frame_truth.TreeBox objects."""
    msg = FrameTruth(header=Header(stamp=stamp, frame_id=frame_id))
    for b in boxes:
        msg.trees.append(TreeBox(tree_id=b.tree_id, x_min=b.x_min, y_min=b.y_min, x_max=b.x_max,
                                 y_max=b.y_max, fully_in_view=bool(b.fully_in_view),
                                 in_depth_range=bool(b.in_depth_range),
                                 visible_fraction=b.visible_fraction, distance=b.distance,
                                 height=b.height))
    return msg
