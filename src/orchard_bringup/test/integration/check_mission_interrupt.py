#!/usr/bin/env python3
"""Rostest check of mission_interrupt.test: stops the mission executive in the middle of its first
data-collection hover (rosnode kill: the same shutdown path as Ctrl-C) and checks that it left a
closed, readable bag and a partial mission.json saying where it stopped and why.

~output (folder), ~timeout (s, wall, to reach the first recording).
"""
import json
import os
import sys
import threading
import time
import unittest

import rosbag
import rosnode
import rospy
import rostest
from orchard_msgs.msg import RecordingGate


class MissionInterruptTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("check_mission_interrupt")
        cls.output = rospy.get_param("~output")
        timeout = float(rospy.get_param("~timeout", 1200.0))
        started = time.time()
        recording = threading.Event()
        rospy.Subscriber("/mission/recording", RecordingGate, lambda m: recording.set() if m.recording else None)
        cls.recorded = recording.wait(timeout)
        rospy.sleep(1.0)   # a few frames into the bag (sim time)
        cls.killed = rosnode.kill_nodes(["/mission"])
        path = os.path.join(cls.output, "mission.json")
        cls.mission = None
        end = time.time() + 120.0
        while time.time() < end:
            if os.path.isfile(path) and os.path.getmtime(path) > started and not os.path.exists(os.path.join(cls.output, "mission.bag.active")):
                with open(path) as f:
                    data = json.load(f)
                if data["mission"]["stopped_in"] and data["mission"]["reason"]:
                    cls.mission = data
                    if not rosnode.rosnode_ping("/mission", max_count=1):
                        break
            time.sleep(0.5)

    def test_partial_mission_json(self):
        self.assertTrue(self.recorded, "the mission never started recording")
        self.assertIsNotNone(self.mission, "no mission.json with stopped_in after the kill")
        m = self.mission["mission"]
        self.assertFalse(m["finished"])
        self.assertEqual(m["stopped_in"], "HOVERING")
        self.assertIn("shutdown", m["reason"])

    def test_bag_closed_and_readable(self):
        bag_path = os.path.join(self.output, "mission.bag")
        self.assertFalse(os.path.exists(bag_path + ".active"))
        with rosbag.Bag(bag_path) as bag:
            topics = bag.get_type_and_topic_info().topics
            self.assertIn("/tf_static", topics)
            self.assertGreater(sum(i.message_count for t, i in topics.items() if t.startswith("/camera/")), 0)


if __name__ == "__main__":
    rostest.rosrun("orchard_bringup", "check_mission_interrupt", MissionInterruptTest, sys.argv)
