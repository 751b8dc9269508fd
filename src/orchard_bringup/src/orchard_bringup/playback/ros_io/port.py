"""The playback's publishers: /clock, /tf_static, the played topics and the mapper's cloud topic;
and the subscribers of the detectors' answers, which feed the AnswerTracker."""
import rospy
from geometry_msgs.msg import TransformStamped
from orchard_msgs.msg import TreeDetectionArray
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, PointCloud2
from std_msgs.msg import UInt64
from tf2_msgs.msg import TFMessage

from ..bag_inspection import TF_STATIC_TOPIC
from ..camera_pose import camera_attitude, fixed_transforms
from ..frame_log import detection_records
from ..layout import LATCHED_TOPICS, PCP, YOLO
from ..static_tf import StaticTransforms
from .log import log


class RosPort:
    """The port of step_pass.StepPlayer on ROS, and the publishers the other passes use."""

    def __init__(self, cfg, plan):
        self.cfg, self.plan = cfg, plan
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10)
        self.static_pub = rospy.Publisher(TF_STATIC_TOPIC, TFMessage, queue_size=1, latch=True)
        self.mapping_pub = rospy.Publisher(cfg.mapping_points, PointCloud2, queue_size=5) if plan.mapping else None
        self.static = StaticTransforms()
        self.pubs = {}
        self.last_clock = None

    def is_shutdown(self):
        return rospy.is_shutdown()

    def publish_clock(self, t):
        if self.last_clock is None or t > self.last_clock:
            self.last_clock = t
            self.clock_pub.publish(Clock(clock=rospy.Time.from_sec(t)))

    def publish_static(self, transforms):
        self.static_pub.publish(TFMessage(transforms=self.static.merge(transforms)))

    def publisher(self, topic, msg_class):
        if topic not in self.pubs:
            # Topics the mission recorded once, latched, are latched again for late subscribers.
            self.pubs[topic] = rospy.Publisher(topic, msg_class, queue_size=10, latch=topic in LATCHED_TOPICS)
        return self.pubs[topic]

    def publish(self, topic, msg):
        pub = self.mapping_pub if topic == self.cfg.mapping_points else self.publisher(topic, type(msg))
        pub.publish(msg)

    def out_topic(self, topic):
        return self.plan.redirects.get(topic, topic)

    def prepare_publishers(self, bag):
        """One publisher per played topic, typed from its first message, so detectors can connect."""
        decode = self.plan.decode()
        for topic in self.plan.play_topics:
            if topic == TF_STATIC_TOPIC:
                continue
            if topic in decode:
                self.publisher(decode[topic], Image)
                continue
            for _, msg, _ in bag.read_messages(topics=[topic]):
                self.publisher(self.out_topic(topic), type(msg))
                break

    def fixed_camera(self, info):
        """map -> camera_frame (and missing optical frames) on /tf_static when the plan has no tf."""
        if not self.plan.fixed_camera:
            return
        frames = [info.frame_ids.get(s.bag_topic, "") for s in (self.plan.color, self.plan.pcp_stream)]
        pitch, roll, how = camera_attitude(info, self.cfg.gravity, self.cfg.camera_pitch)
        log("info", "fixed camera attitude: %s" % how)
        out = [_transform_msg(parent, child, tr, q, info.start) for parent, child, tr, q in fixed_transforms(
            info, frames, pitch, self.cfg.camera_height, self.cfg.map_frame, self.cfg.camera_frame, roll)]
        log("info", "no tf to %s: fixed %s" % (self.cfg.map_frame, ", ".join(
            "%s -> %s" % (m.header.frame_id, m.child_frame_id) for m in out)))
        self.publish_static(out)

    def readers(self, topic):
        """Subscribers connected to the publisher of ``topic`` (a played topic or the mapper's)."""
        pub = self.mapping_pub if topic == self.cfg.mapping_points and topic not in self.pubs else self.pubs[topic]
        return pub.get_num_connections()


def _transform_msg(parent, child, translation, rotation, stamp):
    m = TransformStamped()
    m.header.stamp = rospy.Time.from_sec(stamp)
    m.header.frame_id, m.child_frame_id = parent, child
    m.transform.translation.x, m.transform.translation.y, m.transform.translation.z = translation
    (m.transform.rotation.x, m.transform.rotation.y, m.transform.rotation.z, m.transform.rotation.w) = rotation
    return m


def subscribe_answers(tracker, mapping):
    """Subscribers of /pcp/detections, /yolo/detections, PCP's dropped counter and, when mapping,
    the mapper's /octomap_point_cloud_centers; they report to ``tracker``."""
    def on_detections(msg, method):
        tracker.detections(method, msg.header.stamp.to_sec(), detection_records(msg.detections))

    subs = [rospy.Subscriber("/pcp/detections", TreeDetectionArray, on_detections, PCP, queue_size=100),
            rospy.Subscriber("/yolo/detections", TreeDetectionArray, on_detections, YOLO, queue_size=100),
            rospy.Subscriber("/pcp/pcp/dropped", UInt64, lambda msg: tracker.dropped(msg.data), queue_size=10)]
    if mapping:
        subs.append(rospy.Subscriber("/octomap_point_cloud_centers", PointCloud2,
                                     lambda msg: tracker.map_updated(msg.header.stamp.to_sec()), queue_size=5))
    return subs
