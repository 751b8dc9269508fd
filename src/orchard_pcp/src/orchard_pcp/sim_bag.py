"""A rosbag of simulated D435i frames, with the simulator's own topics, frames and message layout.

The frames come from orchard_pcp.frames (camera horizontal between the rows) and every message is
built by orchard_sim.ros_conversions, the functions the simulator's node publishes with, so the
bag plays like one recorded from ``roslaunch orchard_sim sim.launch``: /tf (map -> odom ->
base_link -> camera_link -> camera_depth_optical_frame), /camera/depth/color/points,
/camera/depth/image_rect_raw (16UC1 mm) + camera_info, /sim/ground_truth/frame (boxes in the depth
image here). Needs rospy's message classes (not a master).
"""
import types

import numpy as np

from .frames import iter_frames

DEPTH_OPTICAL = "camera_depth_optical_frame"


def write_sim_bag(path, cfg, limit=None, period=0.5, start=1.0):
    """Writes the frames of FramesConfig ``cfg`` to the bag ``path``; returns the frame records."""
    import rosbag
    import rospy
    from orchard_plumbing import messages
    from orchard_sim import ros_conversions as conv
    from orchard_sim.camera_model import T_base_camera_link, T_link_depth_optical, T_map_base
    from orchard_sim.depth_noise import to_depth_image_mm
    from tf2_msgs.msg import TFMessage

    from .frames import camera_setup

    cam = camera_setup(cfg)
    intr = cam.depth_intrinsics()
    records = []
    with rosbag.Bag(path, "w") as bag:
        for k, frame in enumerate(iter_frames(cfg, limit=limit)):
            stamp = rospy.Time.from_sec(start + k * period)
            x, y, z, yaw, pitch = frame.base_pose
            tfs = [messages.transform_msg(np.eye(4), "map", "odom", stamp),
                   messages.transform_msg(T_map_base(x, y, z, yaw), "odom", "base_link", stamp),
                   messages.transform_msg(T_base_camera_link(pitch, cam), "base_link", "camera_link", stamp),
                   messages.transform_msg(T_link_depth_optical(), "camera_link", DEPTH_OPTICAL, stamp)]
            bag.write("/tf", TFMessage(transforms=tfs), stamp)
            h, w = frame.depth.shape
            rgb = np.zeros((h, w, 3), np.uint8)
            bag.write("/camera/depth/color/points", conv.cloud_msg(frame.cloud, rgb, DEPTH_OPTICAL, stamp), stamp)
            bag.write("/camera/depth/camera_info", intr.camera_info(DEPTH_OPTICAL, stamp), stamp)
            bag.write("/camera/depth/image_rect_raw",
                      conv.image_msg(to_depth_image_mm(frame.depth), "16UC1", DEPTH_OPTICAL, stamp), stamp)
            boxes = [types.SimpleNamespace(**b) for b in frame.record["trees"]]
            bag.write("/sim/ground_truth/frame", conv.frame_truth_msg(boxes, stamp, DEPTH_OPTICAL), stamp)
            frame.record["stamp"] = stamp.to_sec()
            records.append(frame.record)
    return records
