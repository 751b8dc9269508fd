"""orchard_msgs <-> the fusion's records (records.py), for nodes/tree_fusion: pure functions of
messages, no rospy, no master. Non-finite numbers become NaN; a box with one becomes all zeros."""
import math

from geometry_msgs.msg import Point
from orchard_msgs.msg import TreeDetection, TreeDetectionArray
from orchard_plumbing import messages

from .records import Detection, DetectionFrame, TruthBox, TruthFrame, TruthTree
from .session import published_estimate


def finite_or_nan(v):
    return float(v) if v is not None and math.isfinite(v) else float("nan")


def detection_from_msg(d):
    """Detection of an orchard_msgs/TreeDetection (confidence 0 when not finite)."""
    box = tuple(finite_or_nan(v) for v in (d.box_x_min, d.box_y_min, d.box_x_max, d.box_y_max))
    if not all(math.isfinite(v) for v in box):
        box = (0.0, 0.0, 0.0, 0.0)
    conf = finite_or_nan(d.confidence)
    return Detection(method=str(d.method), confidence=conf if math.isfinite(conf) else 0.0,
                     position=(finite_or_nan(d.position.x), finite_or_nan(d.position.y), finite_or_nan(d.position.z)),
                     height=finite_or_nan(d.height), width=finite_or_nan(d.width),
                     trunk_diameter=finite_or_nan(d.trunk_diameter), distance=finite_or_nan(d.distance), box=box,
                     point_count=int(d.point_count), tree_id=int(d.tree_id))


def detection_to_msg(d):
    m = TreeDetection(method=d.method, confidence=d.confidence, height=d.height, width=d.width,
                      trunk_diameter=d.trunk_diameter, distance=d.distance, point_count=int(d.point_count),
                      tree_id=int(d.tree_id))
    m.position = Point(*d.position)
    m.box_x_min, m.box_y_min, m.box_x_max, m.box_y_max = d.box
    return m


def detection_frame(msg, pose_of):
    """DetectionFrame of an orchard_msgs/TreeDetectionArray; pose_of(header): the camera pose (4x4)
    at its stamp, or None, asked once the detections converted (a malformed one costs no tf wait)."""
    return DetectionFrame(stamp=msg.header.stamp.to_sec(), frame_id=msg.header.frame_id,
                          detections=[detection_from_msg(d) for d in msg.detections],
                          processing_time=finite_or_nan(msg.processing_time), T_map_frame=pose_of(msg.header))


def fused_array_msg(frame, stamp):
    """orchard_msgs/TreeDetectionArray of a fused DetectionFrame; ``stamp``: its header stamp (a rospy.Time)."""
    arr = TreeDetectionArray(detections=[detection_to_msg(d) for d in frame.detections],
                             processing_time=frame.processing_time)
    arr.header.stamp = stamp
    arr.header.frame_id = frame.frame_id
    return arr


def trees_from_msg(msg):
    """[TruthTree] of an orchard_msgs/TreeArray (the map's or the simulator's truth)."""
    return [TruthTree(id=t.id, x=t.x, y=t.y, row=t.row, height=t.height, trunk_diameter=t.trunk_diameter,
                      crown_width=t.crown_width) for t in messages.trees_from_msg(msg)]


def truth_frame_from_msg(msg, color_camera):
    """TruthFrame of an orchard_msgs/FrameTruth; the image size is the colour camera's (0 x 0 before
    its camera_info came)."""
    width, height = (color_camera.width, color_camera.height) if color_camera is not None else (0, 0)
    boxes = [TruthBox(int(b.tree_id), (finite_or_nan(b.x_min), finite_or_nan(b.y_min), finite_or_nan(b.x_max),
                                       finite_or_nan(b.y_max)),
                      bool(b.fully_in_view), bool(b.in_depth_range), finite_or_nan(b.visible_fraction),
                      finite_or_nan(b.distance), finite_or_nan(b.height)) for b in msg.trees]
    return TruthFrame(msg.header.stamp.to_sec(), width, height, boxes)


def gate_switch(msg):
    """(stamp, recording) of an orchard_msgs/RecordingGate, or None for the mission's initial "off"
    published before its clock ran (the gate is closed already); ValueError for an unstamped "on".

    The switch's own stamp counts: the time it arrives varies with the load (live) and with the
    clock's delivery (replay), and a frame beside a switch would count in one run only."""
    stamp = msg.header.stamp.to_sec()
    if not stamp > 0:
        if msg.recording:
            raise ValueError("a recording gate switched on without a stamp")
        return None
    return stamp, bool(msg.recording)


def published_records(trees):
    """TreeRecords of /trees/fused for FusionSession.trees() entries (session.published_estimate)."""
    return [messages.TreeRecord(z=0.0, **published_estimate(t)) for t in trees]
