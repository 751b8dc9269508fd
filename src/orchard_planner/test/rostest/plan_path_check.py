#!/usr/bin/env python3
"""rostest node for plan_path.test: calls /plan_path on planner_node with the synthetic orchard
(rows along x at y = 0, 4, 8 m; trees at x = 0, 1.5, 3, 4.5 m; 1.5-3 m tall)."""
import math
import unittest

import rospy
import rostest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from orchard_msgs.msg import Octomap
from orchard_msgs.srv import PlanPath, PlanPathRequest

TRUNKS = [(1.5 * t, 4.0 * r) for r in range(3) for t in range(4)]


def pose(x, y, z, yaw=0.0, frame="map"):
    p = PoseStamped()
    p.header.frame_id = frame
    p.pose.position.x, p.pose.position.y, p.pose.position.z = x, y, z
    p.pose.orientation.z, p.pose.orientation.w = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
    return p


class PlanPathTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("plan_path_check")
        cls.paths = []
        cls.sub = rospy.Subscriber("/planned_path", Path, cls.paths.append)
        rospy.wait_for_service("/plan_path", timeout=60.0)
        cls.plan = rospy.ServiceProxy("/plan_path", PlanPath)
        # The map arrives on a latched topic: wait until the node has it (NO_MAP until then).
        deadline = rospy.Time.now() + rospy.Duration(30.0)
        while not rospy.is_shutdown() and rospy.Time.now() < deadline:
            res = cls.call(pose(-1.0, 2.0, 1.2), pose(-1.0, 2.5, 1.2))
            if not res.message.startswith("NO_MAP"):
                break
            rospy.sleep(0.2)

    @classmethod
    def call(cls, start, goal, planner="", time_limit=0.0):
        req = PlanPathRequest()
        req.start, req.goal, req.planner, req.time_limit = start, goal, planner, time_limit
        return cls.plan(req)

    def check_around_trees(self, res, start, goal):
        self.assertTrue(res.success, res.message)
        self.assertTrue(res.message.startswith("SUCCESS"), res.message)
        self.assertEqual(res.path.header.frame_id, "map")
        pts = [p.pose.position for p in res.path.poses]
        self.assertGreaterEqual(len(pts), 2)
        for a, b in ((pts[0], start.pose.position), (pts[-1], goal.pose.position)):
            self.assertAlmostEqual(a.x, b.x, places=6)
            self.assertAlmostEqual(a.y, b.y, places=6)
            self.assertAlmostEqual(a.z, b.z, places=6)
        straight = math.dist((pts[0].x, pts[0].y, pts[0].z), (pts[-1].x, pts[-1].y, pts[-1].z))
        length = sum(math.dist((p.x, p.y, p.z), (q.x, q.y, q.z)) for p, q in zip(pts, pts[1:]))
        self.assertAlmostEqual(res.length, length, places=3)
        # The straight line crosses two rows: the planner, not the direct segment, made the path.
        self.assertNotIn("planned with direct", res.message)
        self.assertGreater(res.length, straight + 0.05, "a detour around the trees was expected")
        self.assertGreater(res.planning_time, 0.0)
        # Below the lowest crown top (1.5 m), every point keeps drone radius + trunk radius from
        # the trunk axes.
        for p in pts:
            if p.z < 1.5:
                for tx, ty in TRUNKS:
                    self.assertGreater(math.hypot(p.x - tx, p.y - ty), 0.35, "path point %s near a trunk" % p)

    def test_1_around_the_rows(self):
        # Lane between rows 0 and 1 (y = 2) to the outer lane beyond row 2 (y = 10): the straight
        # line crosses rows 1 and 2.
        start, goal = pose(2.25, 2.0, 1.2), pose(2.25, 10.0, 1.2, yaw=1.0)
        res = self.call(start, goal)
        self.check_around_trees(res, start, goal)
        # /planned_path carries this path (earlier, shorter ones may be queued before it).
        deadline = rospy.Time.now() + rospy.Duration(5.0)
        while rospy.Time.now() < deadline and not any(p.header.stamp == res.path.header.stamp for p in self.paths):
            rospy.sleep(0.05)
        published = [p for p in self.paths if p.header.stamp == res.path.header.stamp]
        self.assertTrue(published, "this path never came on /planned_path")
        self.assertEqual(len(published[-1].poses), len(res.path.poses))

    def test_2_other_planner(self):
        start, goal = pose(2.25, 2.0, 1.2), pose(2.25, 10.0, 1.2)
        res = self.call(start, goal, planner="RRTstar", time_limit=0.3)
        self.check_around_trees(res, start, goal)

    def test_3_goal_in_a_crown_fails(self):
        res = self.call(pose(2.25, 2.0, 1.2), pose(1.5, 4.0, 1.2))
        self.assertFalse(res.success)
        self.assertTrue(res.message.startswith("GOAL_IN_COLLISION"), res.message)
        self.assertIn("goal", res.message)
        self.assertEqual(len(res.path.poses), 0)

    def test_4_goal_out_of_bounds_fails(self):
        res = self.call(pose(2.25, 2.0, 1.2), pose(2.25, 2.0, 10.0))
        self.assertFalse(res.success)
        self.assertTrue(res.message.startswith("GOAL_OUT_OF_BOUNDS"), res.message)

    def test_5_bad_requests_fail(self):
        res = self.call(pose(2.25, 2.0, 1.2), pose(2.25, 10.0, 1.2), planner="PRM")
        self.assertFalse(res.success)
        self.assertTrue(res.message.startswith("INVALID_REQUEST"), res.message)
        res = self.call(pose(2.25, 2.0, 1.2, frame="odom"), pose(2.25, 10.0, 1.2))
        self.assertFalse(res.success)
        self.assertIn("frame", res.message)

    def test_6_malformed_map_is_ignored(self):
        pub = rospy.Publisher("/octomap_binary", Octomap, queue_size=1, latch=True)
        bad = Octomap()
        bad.header.frame_id = "map"
        bad.binary, bad.id, bad.resolution = True, "OcTree", 0.1
        bad.data = [-1] * 64  # every node claims children: deeper than any octree
        deadline = rospy.Time.now() + rospy.Duration(5.0)
        while pub.get_num_connections() == 0 and rospy.Time.now() < deadline:
            rospy.sleep(0.05)
        pub.publish(bad)
        rospy.sleep(1.0)
        start, goal = pose(2.25, 2.0, 1.2), pose(2.25, 10.0, 1.2)
        self.check_around_trees(self.call(start, goal), start, goal)


if __name__ == "__main__":
    rostest.rosrun("orchard_planner", "plan_path", PlanPathTest)
