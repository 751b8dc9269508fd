#!/usr/bin/env python3
"""Rostest check of mission.test with perception on, in one node (rostest relaunches the
whole launch file for each <test>, so a second test node would see a second mission): first
check_mission.py's MissionTest (the flight, bag, map, report figures), then MissionPerceptionTest:
report.json against the issue's criteria, the report in a headless browser, and the mission's bag
played through playback.launch (on a ROS master of its own, so the mission's simulator and clock stay
out of it) giving the live run's per-tree heights.

Parameters: check_mission.py's, and ~pcp_trees_min (trees PCP must detect: the default world's two
tallest middle-row trees cannot fit PCP's ROI from a 4 m lane, README), ~height_error_max_cm,
~deviation_max_m, ~replay_tolerance_m (per-tree heights of the replay, which is given only the
frames the live detectors answered), ~replay_tolerance_yolo_m (a method whose live fusion lost a
frame its detector answered: one view more or fewer of a tree's ~20 moves its mean by centimetres),
~playback_timeout (s, wall).
"""
import json
import os
import socket
import subprocess
import sys
import time
import unittest

import rospy
import rostest
from check_mission import MissionTest
from orchard_bringup.report.browser_check import broken_images, check_html

METHODS_EVERY_TREE = ("yolov3-tiny", "fused")     # detect every tree at least once
METHODS_HEIGHT = ("pcp", "fused")                 # height mean error within ~height_error_max_cm
METHODS_REPLAYED = ("pcp", "fused", "yolov3-tiny")


STARTED = time.time()     # the node starts with the launch: older files are a previous run's


def load_fresh_json(path, since):
    """The JSON at path when it was written after `since`, else None."""
    try:
        if os.path.getmtime(path) < since:
            return None
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def free_port():
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def per_tree_heights(perception, method):
    """{tree id: mean height} of one method in a perception.json."""
    out = {}
    for t in perception["trees"]:
        h = t["height"].get(method) or {}
        if h.get("mean") is not None:
            out[t["id"]] = h["mean"]
    return out


class MissionPerceptionTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.output = rospy.get_param("~output")
        since = STARTED
        deadline = time.time() + float(rospy.get_param("~timeout", 1500.0))
        cls.pcp_trees_min = int(rospy.get_param("~pcp_trees_min"))
        cls.height_error_max_cm = float(rospy.get_param("~height_error_max_cm", 10.0))
        cls.deviation_max_m = float(rospy.get_param("~deviation_max_m", 0.05))
        cls.replay_tolerance = dict(pcp=float(rospy.get_param("~replay_tolerance_m", 0.01)))
        cls.replay_tolerance["fused"] = cls.replay_tolerance["pcp"]
        cls.replay_tolerance["yolov3-tiny"] = float(rospy.get_param("~replay_tolerance_yolo_m", 0.02))
        cls.mission = cls.report = cls.live = cls.replay = None
        while time.time() < deadline and not rospy.is_shutdown():
            mission = load_fresh_json(os.path.join(cls.output, "mission.json"), since)
            report = load_fresh_json(os.path.join(cls.output, "report.json"), since)
            if mission and mission["mission"]["states"][-1:] in (["DONE"], ["ABORTED"]) and report:
                cls.mission, cls.report = mission, report
                cls.live = load_fresh_json(os.path.join(cls.output, "perception.json"), since)
                break
            time.sleep(2.0)
        if cls.mission is not None and cls.mission["mission"]["finished"]:
            cls.replay = cls.play_bag(float(rospy.get_param("~playback_timeout", 900.0)))

    @classmethod
    def play_bag(cls, timeout):
        """perception.json of playback.launch on the mission's bag, on a master of its own."""
        folder = os.path.join(cls.output, "playback")
        port = free_port()
        env = dict(os.environ, ROS_MASTER_URI="http://localhost:%d" % port)
        cmd = ["roslaunch", "-p", str(port), "orchard_bringup", "playback.launch",
               "bag:=" + os.path.join(cls.output, "mission.bag"), "output:=" + folder, "frames:=answered"]
        rospy.loginfo("[check_mission_perception] %s", " ".join(cmd))
        started = time.time()
        with open(os.path.join(cls.output, "playback.log"), "w") as log:
            try:
                rc = subprocess.call(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, timeout=timeout)
            except subprocess.TimeoutExpired:
                rc = "timeout"
        rospy.loginfo("[check_mission_perception] playback ended (%s) after %.0f s", rc, time.time() - started)
        return load_fresh_json(os.path.join(folder, "perception.json"), started)

    def setUp(self):
        self.assertIsNotNone(self.report, "no fresh report.json of a finished mission within the timeout")
        self.assertTrue(self.mission["mission"]["finished"], self.mission["mission"].get("reason"))

    def test_every_tree_detected_by_yolo_and_fused(self):
        total = self.mission["world"]["trees"]
        for method in METHODS_EVERY_TREE:
            h = self.report["height"][method]
            self.assertTrue(h["ran"], (method, h))
            self.assertEqual(h["trees_detected"], total, (method, h))

    def test_pcp_detects_every_tree_that_fits_its_roi(self):
        h = self.report["height"]["pcp"]
        self.assertTrue(h["ran"], h)
        self.assertGreaterEqual(h["trees_detected"], self.pcp_trees_min, h)

    def test_height_error_of_pcp_and_fused(self):
        for method in METHODS_HEIGHT:
            h = self.report["height"][method]
            self.assertGreater(h["trees_scored"], 0, (method, h))
            self.assertLessEqual(h["mean_error_cm"], self.height_error_max_cm, (method, h))

    def test_tree_positions_within_the_papers_deviation(self):
        loc = self.report["localisation"]
        self.assertTrue(loc["ran"], loc)
        self.assertEqual(loc["found"], self.mission["world"]["trees"], loc)
        self.assertLessEqual(loc["max_deviation_m"], self.deviation_max_m, loc)

    def test_detection_table_has_every_method(self):
        det = self.report["detection"]
        for method in ("yolov3-tiny", "pcp", "fused"):
            self.assertTrue(det[method]["ran"], (method, det[method]))
        for iou in ("iou_0.25", "iou_0.50", "iou_0.75"):
            self.assertIsNotNone(det["yolov3-tiny"][iou]["precision"], iou)

    def test_report_html_renders_every_plot_in_a_browser(self):
        result = check_html(os.path.join(self.output, "report.html"))
        self.assertEqual(broken_images(result), [])
        n_examples = len(self.report["examples"])
        self.assertGreater(n_examples, 0)
        self.assertEqual(len(result["images"]), len(self.report["plots"]) + n_examples, result["images"])

    def test_replay_gives_the_live_per_tree_heights(self):
        """The replay gives each detector only the frames its live run answered (frames:=answered, from
        the detections the bag records), so per-tree heights agree within ~replay_tolerance_m however
        busy the machine was. Only where the live fusion itself lost a frame that its detector
        answered (its own queue, under load) do the counts differ; that method, and the fused
        heights then, are held to ~replay_tolerance_yolo_m."""
        self.assertIsNotNone(self.live, "the live run wrote no perception.json")
        self.assertIsNotNone(self.replay, "playback.launch on mission.bag wrote no perception.json "
                                          "(%s)" % os.path.join(self.output, "playback.log"))
        loose = self.replay_tolerance["yolov3-tiny"]
        tol = {}
        for method in ("pcp", "yolov3-tiny"):
            frames = [doc["methods"][method].get("frames") for doc in (self.live, self.replay)]
            tol[method] = self.replay_tolerance["pcp"] if frames[0] == frames[1] else loose
            rospy.loginfo("[check_mission_perception] %s frames live / replayed: %s / %s: held to %.2f m",
                          method, frames[0], frames[1], tol[method])
        # The fused detector is YOLO-gated PCP: a frame either skipped moves it.
        tol["fused"] = max(tol["pcp"], tol["yolov3-tiny"])
        for method in METHODS_REPLAYED:
            live, replay = per_tree_heights(self.live, method), per_tree_heights(self.replay, method)
            self.assertEqual(sorted(replay), sorted(live), method)
            for tree, height in live.items():
                delta = tol[method]
                self.assertAlmostEqual(replay[tree], height, delta=delta,
                                       msg="%s tree %d: live %.3f m, replay %.3f m" % (method, tree, height,
                                                                                      replay[tree]))


def suite():
    """MissionTest first: its set-up waits for the mission to end."""
    loader = unittest.TestLoader()
    return unittest.TestSuite([loader.loadTestsFromTestCase(MissionTest),
                               loader.loadTestsFromTestCase(MissionPerceptionTest)])


if __name__ == "__main__":
    rospy.init_node("check_mission_perception")
    rostest.rosrun("orchard_bringup", "check_mission_perception", "__main__.suite", sys.argv)
