#!/usr/bin/env python3
"""rostest node for sim_topics.test: two fly_to goals, then rates, frames and tf of every stream."""
import math
import threading
import unittest

import actionlib
import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from orchard_msgs.msg import CollisionEvent, FlyToAction, FlyToGoal, FrameTruth, TreeArray
from sensor_msgs.msg import CameraInfo, Image, PointCloud2
from std_srvs.srv import Trigger

FPS = 15.0
TOPICS = {
    "/camera/color/image_raw": (Image, "camera_color_optical_frame"),
    "/camera/color/camera_info": (CameraInfo, "camera_color_optical_frame"),
    "/camera/depth/image_rect_raw": (Image, "camera_depth_optical_frame"),
    "/camera/depth/camera_info": (CameraInfo, "camera_depth_optical_frame"),
    "/camera/aligned_depth_to_color/image_raw": (Image, "camera_color_optical_frame"),
    "/camera/aligned_depth_to_color/camera_info": (CameraInfo, "camera_color_optical_frame"),
    "/camera/depth/color/points": (PointCloud2, "camera_depth_optical_frame"),
    "/sim/ground_truth/frame": (FrameTruth, "camera_color_optical_frame"),
}


class SimTopics(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("sim_topics_check")
        cls.lock = threading.Lock()
        cls.stamps = {t: [] for t in TOPICS}
        cls.frames = {t: set() for t in TOPICS}
        cls.last = {}
        cls.odom = []
        for topic, (cls_type, _) in TOPICS.items():
            rospy.Subscriber(topic, cls_type, cls.make_cb(topic), queue_size=200, buff_size=2 ** 26)
        rospy.Subscriber("/odom", Odometry, lambda m: cls.odom.append(m), queue_size=200)
        cls.tf_buffer = tf2_ros.Buffer(rospy.Duration(600))
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        cls.client = actionlib.SimpleActionClient("/drone/fly_to", FlyToAction)
        assert cls.client.wait_for_server(rospy.Duration(120)), "no /drone/fly_to server"

    @classmethod
    def make_cb(cls, topic):
        def cb(msg):
            with cls.lock:
                cls.stamps[topic].append(msg.header.stamp.to_sec())
                cls.frames[topic].add(msg.header.frame_id)
                cls.last[topic] = msg
        return cb

    def fly(self, x, y, z, yaw):
        goal = FlyToGoal()
        goal.target = PoseStamped()
        goal.target.header.frame_id = "map"
        goal.target.pose.position.x, goal.target.pose.position.y, goal.target.pose.position.z = x, y, z
        goal.target.pose.orientation.z, goal.target.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        goal.speed, goal.tolerance, goal.gimbal_pitch = 1.5, 0.1, 0.0
        self.client.send_goal(goal)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(300)), "fly_to timed out")
        return self.client.get_result()

    def test_1_flight_and_streams(self):
        truth = rospy.wait_for_message("/sim/ground_truth/trees", TreeArray, timeout=60)
        self.assertEqual(len(truth.trees), 15)
        rospy.wait_for_service("/drone/takeoff", 60)
        takeoff = rospy.ServiceProxy("/drone/takeoff", Trigger)()
        self.assertTrue(takeoff.success, takeoff.message)
        start = rospy.get_time()
        first = truth.trees[0].position
        for goal in [(first.x - 1.0, first.y - 2.0, 1.5, 0.0), (first.x + 2.0, first.y - 2.0, 2.0, 0.5)]:
            result = self.fly(*goal)
            self.assertTrue(result.success, result.message)
            p = result.final_pose.pose.position
            self.assertLess(math.dist((p.x, p.y, p.z), goal[:3]), 0.1 + 1e-6)
        end = rospy.get_time()
        self.assertGreater(end - start, 2.0)
        rospy.sleep(0.5)

        with self.lock:
            stamps = {t: np.array(sorted(set(s))) for t, s in self.stamps.items()}
            frames = {t: set(f) for t, f in self.frames.items()}
            last = dict(self.last)
        for topic, (_, frame) in TOPICS.items():
            s = stamps[topic]
            window = s[(s >= start) & (s <= end)]
            self.assertGreater(len(window), 10, topic)
            rate = (len(window) - 1) / (window[-1] - window[0])
            self.assertAlmostEqual(rate, FPS, delta=0.02 * FPS, msg="%s at %.2f Hz" % (topic, rate))
            gaps = np.diff(window)
            self.assertLess(gaps.max(), 1.5 / FPS, "%s skipped a frame (gap %.3f s)" % (topic, gaps.max()))
            self.assertEqual(frames[topic], {frame}, topic)

        # Streams of one frame share a stamp; sizes agree with their camera_info.
        color, cinfo = last["/camera/color/image_raw"], last["/camera/color/camera_info"]
        depth, dinfo = last["/camera/depth/image_rect_raw"], last["/camera/depth/camera_info"]
        cloud = last["/camera/depth/color/points"]
        self.assertEqual((color.width, color.height), (cinfo.width, cinfo.height))
        self.assertEqual((color.width, color.height), (640, 480))
        self.assertEqual(color.encoding, "rgb8")
        self.assertEqual(depth.encoding, "16UC1")
        self.assertEqual((depth.width, depth.height), (dinfo.width, dinfo.height))
        self.assertEqual((cloud.width, cloud.height), (depth.width, depth.height))
        common = set(stamps["/camera/color/image_raw"]) & set(stamps["/camera/depth/color/points"])
        self.assertGreater(len(common), 10)

        # The cloud and the depth image of the same frame agree to within the mm quantisation.
        depth_by_stamp = depth.header.stamp
        if cloud.header.stamp == depth_by_stamp:
            d = np.frombuffer(depth.data, dtype=np.uint16).reshape(depth.height, depth.width) / 1000.0
            pts = np.frombuffer(cloud.data, dtype=np.float32).reshape(cloud.height, cloud.width, 4)
            valid = d > 0
            self.assertTrue(np.isnan(pts[..., 2][~valid]).all())
            self.assertLess(np.abs(pts[..., 2][valid] - d[valid]).max(), 0.0006)

        # tf: map -> every camera frame resolves at a frame stamp, and matches /odom.
        stamp = color.header.stamp
        for child in ["base_link", "camera_link", "camera_color_optical_frame", "camera_depth_optical_frame"]:
            self.tf_buffer.lookup_transform("map", child, stamp, rospy.Duration(5))
        odom = min(self.odom, key=lambda m: abs(m.header.stamp.to_sec() - stamp.to_sec()))
        base = self.tf_buffer.lookup_transform("map", "base_link", odom.header.stamp, rospy.Duration(5))
        self.assertAlmostEqual(base.transform.translation.x, odom.pose.pose.position.x, places=4)
        self.assertAlmostEqual(base.transform.translation.z, odom.pose.pose.position.z, places=4)
        # Horizontal gimbal: the optical z axis is horizontal.
        opt = self.tf_buffer.lookup_transform("map", "camera_color_optical_frame", stamp, rospy.Duration(5))
        q = opt.transform.rotation
        z_axis_z = 1 - 2 * (q.x ** 2 + q.y ** 2)  # R[2, 2]: map z of the optical axis
        self.assertLess(abs(z_axis_z), 0.05)

    def test_2_faults_are_reported_and_the_node_survives(self):
        """A NaN goal and an out-of-bounds goal are refused with a reason; a goal through a stem
        aborts with a collision event; the drone still answers afterwards."""
        goal = FlyToGoal()
        goal.target.header.frame_id = "map"
        goal.target.pose.position.x = float("nan")
        goal.target.pose.orientation.w = 1.0
        self.client.send_goal(goal)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(30)))
        result = self.client.get_result()
        self.assertFalse(result.success)
        self.assertIn("x", result.message)
        result = self.fly(0.0, 0.0, 500.0, 0.0)
        self.assertFalse(result.success)
        self.assertIn("bound", result.message)

        truth = rospy.wait_for_message("/sim/ground_truth/trees", TreeArray, timeout=30)
        tree = truth.trees[0]
        self.assertTrue(self.fly(tree.position.x, tree.position.y - 1.8, 0.6, math.pi / 2).success)
        result = self.fly(tree.position.x, tree.position.y + 1.8, 0.6, math.pi / 2)
        self.assertFalse(result.success)
        self.assertIn("collision with tree %d" % tree.id, result.message)
        event = rospy.wait_for_message("/sim/collisions", CollisionEvent, timeout=30)
        self.assertGreaterEqual(event.count, 1)
        self.assertIn("tree %d" % tree.id, event.obstacle)
        # Backing off the way it came works: the node and the drone are alive.
        self.assertTrue(self.fly(tree.position.x, tree.position.y - 1.8, 0.6, math.pi / 2).success)


if __name__ == "__main__":
    rostest.rosrun("orchard_sim", "sim_topics", SimTopics)
