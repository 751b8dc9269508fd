"""ROS messages <-> the shared types (transforms, yaw, trees): pure functions, no rospy, no master.

One conversion of each kind for every package: geometry_msgs transforms and quaternions into
``transforms``' 4x4 arrays and back, and orchard_msgs/TreeArray into ``TreeRecord`` lists.
"""
import math
from dataclasses import dataclass

from geometry_msgs.msg import Point, Quaternion, TransformStamped, Vector3
from orchard_msgs.msg import Tree, TreeArray
from std_msgs.msg import Header

from . import transforms


def _q(msg):
    return (msg.x, msg.y, msg.z, msg.w)


def matrix_from_transform_msg(t):
    """4x4 T_parent_child of a geometry_msgs/Transform; ValueError on a zero or non-finite
    quaternion or translation."""
    p = t.translation
    return transforms.matrix_from_quaternion((p.x, p.y, p.z), _q(t.rotation))


def matrix_from_pose_msg(pose):
    """4x4 of a geometry_msgs/Pose (the pose's frame in its header's frame)."""
    p = pose.position
    return transforms.matrix_from_quaternion((p.x, p.y, p.z), _q(pose.orientation))


def transform_msg(T, parent, child, stamp):
    """geometry_msgs/TransformStamped of a 4x4 T_parent_child."""
    msg = TransformStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = parent
    msg.child_frame_id = child
    msg.transform.translation = Vector3(*(float(v) for v in T[:3, 3]))
    msg.transform.rotation = Quaternion(*transforms.quaternion_from_matrix(T[:3, :3]))
    return msg


def yaw_of(quaternion_msg):
    """Heading (rad) of a geometry_msgs/Quaternion; ValueError when it is no rotation."""
    return transforms.yaw_from_quaternion(_q(quaternion_msg))


def quaternion_msg_from_yaw(yaw):
    """geometry_msgs/Quaternion of a heading (rad)."""
    return Quaternion(*transforms.quaternion_from_yaw(yaw))


@dataclass(frozen=True)
class TreeRecord:
    """One tree of an orchard_msgs/TreeArray (metres; NaN where unknown)."""
    id: int
    row: int
    x: float
    y: float
    z: float
    height: float
    trunk_diameter: float
    crown_width: float
    n_views: int = 0
    height_sigma: float = 0.0


def trees_from_msg(msg):
    """[TreeRecord] of an orchard_msgs/TreeArray, in message order; trees without a finite x, y
    position are left out (they cannot be placed)."""
    out = []
    for t in msg.trees:
        p = t.position
        if not (math.isfinite(p.x) and math.isfinite(p.y)):
            continue
        out.append(TreeRecord(id=int(t.id), row=int(t.row), x=float(p.x), y=float(p.y), z=float(p.z),
                              height=float(t.height), trunk_diameter=float(t.trunk_diameter),
                              crown_width=float(t.crown_width), n_views=int(t.n_views),
                              height_sigma=float(t.height_sigma)))
    return out


def tree_array_msg(trees, stamp, frame_id="map"):
    """orchard_msgs/TreeArray of TreeRecords."""
    msg = TreeArray(header=Header(stamp=stamp, frame_id=frame_id))
    for t in trees:
        msg.trees.append(Tree(id=int(t.id), row=int(t.row), position=Point(float(t.x), float(t.y), float(t.z)),
                              height=float(t.height), trunk_diameter=float(t.trunk_diameter),
                              crown_width=float(t.crown_width), n_views=int(t.n_views),
                              height_sigma=float(t.height_sigma)))
    return msg
