#!/usr/bin/env python3
"""rostest node of fusion.test: hovers in front of each tree of the row, then checks /trees/fused,
/fused/detections and the perception.json that /tree_fusion/save writes."""
import argparse
import json
import math
import os
import shutil
import sys
import threading
import unittest

import actionlib
import numpy as np
import rospy
import rostest
from geometry_msgs.msg import PoseStamped
from orchard_msgs.msg import FlyToAction, FlyToGoal, TreeArray, TreeDetectionArray
from std_srvs.srv import Trigger

DISTANCE = 2.4        # m, camera to stem: the whole crown within the 3 m depth limit
CAMERA_Z = 1.0        # m, optical centre: -0.33 to 2.33 m inside the colour view (58 deg) from 2.4 m
MOUNT_Z = -0.05       # orchard_sim camera.yaml mount_z (camera_link below base_link)
HOVER_S = 5.0         # sim s per tree
OUTPUT = "/tmp/orchard_fusion_test"


class FusionCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("fusion_check")
        shutil.rmtree(OUTPUT, ignore_errors=True)
        cls.lock = threading.Lock()
        cls.fused_trees, cls.fused_dets = None, []
        rospy.Subscriber("/trees/fused", TreeArray, cls._on_trees, queue_size=2)
        rospy.Subscriber("/fused/detections", TreeDetectionArray, cls._on_dets, queue_size=50)
        cls.truth = rospy.wait_for_message("/sim/ground_truth/trees", TreeArray, timeout=120)
        cls.client = actionlib.SimpleActionClient("/drone/fly_to", FlyToAction)
        assert cls.client.wait_for_server(rospy.Duration(120)), "no /drone/fly_to server"
        rospy.wait_for_service("/drone/takeoff", 60)
        res = rospy.ServiceProxy("/drone/takeoff", Trigger)()
        assert res.success, res.message
        rospy.wait_for_service("/tree_fusion/save", 120)
        cls.visited = cls._fly_the_row()
        rospy.sleep(2.0)                                    # let the last frames through both methods

    @classmethod
    def _on_trees(cls, msg):
        with cls.lock:
            cls.fused_trees = msg

    @classmethod
    def _on_dets(cls, msg):
        with cls.lock:
            cls.fused_dets.append(msg)

    @classmethod
    def _fly(cls, x, y, z, yaw):
        g = FlyToGoal()
        g.target = PoseStamped()
        g.target.header.frame_id = "map"
        g.target.pose.position.x, g.target.pose.position.y, g.target.pose.position.z = x, y, z
        g.target.pose.orientation.z, g.target.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        g.speed, g.tolerance, g.gimbal_pitch = 1.5, 0.05, 0.0
        cls.client.send_goal(g)
        assert cls.client.wait_for_result(rospy.Duration(120)), "fly_to timed out"
        res = cls.client.get_result()
        assert res.success, res.message

    @classmethod
    def _fly_the_row(cls):
        trees = sorted(cls.truth.trees, key=lambda t: (t.position.x, t.position.y))
        p = np.array([[t.position.x, t.position.y] for t in trees])
        along = (p[-1] - p[0]) / np.linalg.norm(p[-1] - p[0])
        normal = np.array([-along[1], along[0]])            # the camera looks along +normal
        yaw = math.atan2(normal[1], normal[0])
        for t in trees:
            c = np.array([t.position.x, t.position.y]) - DISTANCE * normal
            cls._fly(c[0], c[1], t.position.z + CAMERA_Z - MOUNT_Z, yaw)
            rospy.sleep(HOVER_S)
        return trees

    def test_1_fused_trees_near_truth(self):
        end = rospy.get_time() + 10.0
        while rospy.get_time() < end and self.fused_trees is None:
            rospy.sleep(0.5)
        with self.lock:
            fused = self.fused_trees
        self.assertIsNotNone(fused, "no /trees/fused")
        self.assertEqual(fused.header.frame_id, "map")
        for t in self.visited:
            near = [f for f in fused.trees if math.hypot(f.position.x - t.position.x, f.position.y - t.position.y) < 0.3]
            self.assertEqual(len(near), 1, "tree %d at (%.2f, %.2f): %d fused trees within 0.3 m" % (
                t.id, t.position.x, t.position.y, len(near)))
            f = near[0]
            self.assertGreaterEqual(f.n_views, 2, "tree %d: %d views" % (t.id, f.n_views))
            self.assertLess(abs(f.height - t.height), 0.3, "tree %d: fused height %.2f, truth %.2f" % (
                t.id, f.height, t.height))
            self.assertTrue(math.isfinite(f.height_sigma) or f.n_views < 2)

    def test_2_fused_detections(self):
        with self.lock:
            dets = [d for m in self.fused_dets for d in m.detections]
        self.assertGreater(len(dets), 0, "no fused detection")
        self.assertTrue(all(d.method == "fused" for d in dets))
        self.assertTrue(all(d.box_x_max > d.box_x_min for d in dets), "a fused detection without its YOLO box")

    def test_3_save_writes_perception_json(self):
        res = rospy.ServiceProxy("/tree_fusion/save", Trigger)()
        self.assertTrue(res.success, res.message)
        with open(os.path.join(OUTPUT, "perception.json")) as f:
            doc = json.load(f)
        for key in ("source", "machine", "methods", "trees", "height", "examples"):
            self.assertIn(key, doc)
        self.assertEqual(doc["source"], "live")
        m = doc["methods"]
        self.assertEqual(m["yolov3"]["ran"], False)
        self.assertIn("reason", m["yolov3"])
        for name in ("pcp", "yolov3-tiny", "fused"):
            self.assertTrue(m[name]["ran"], name)
            self.assertGreater(m[name]["frames"], 0, name)
            self.assertGreater(m[name]["fps"], 0, name)
        pe = m["pcp"]["evaluation"]
        self.assertGreater(pe["tp"], 0, pe)
        self.assertEqual(pe["precision"], pe["tp"] / float(pe["tp"] + pe["fp"]))
        fe = m["fused"]["evaluation"]
        self.assertGreater(fe["tp"], 0, fe)
        ye = m["yolov3-tiny"]["evaluation"]
        for iou in ("iou_0.25", "iou_0.50", "iou_0.75"):
            self.assertGreaterEqual(ye[iou]["tp"] + ye[iou]["fn"], 1, iou)
            for k in ("tp", "fp", "fn", "precision", "recall", "ap"):
                self.assertIn(k, ye[iou])
        self.assertGreater(ye["iou_0.25"]["tp"], 0, ye)
        self.assertGreater(m["yolov3-tiny"]["parameters"], 8e6)
        self.assertEqual(m["yolov3-tiny"]["layers"], 24)
        truth_ids = {t.id for t in self.visited}
        scored = {t["truth"]["id"] for t in doc["trees"] if t["truth"]}
        self.assertTrue(truth_ids <= scored, (truth_ids, scored))
        for name in ("pcp", "fused"):
            self.assertEqual(doc["height"][name]["trees_detected"], len(truth_ids), doc["height"][name])
            self.assertLess(doc["height"][name]["mean_error_cm"], 30.0, doc["height"][name])
        self.assertGreater(len(doc["examples"]), 0)
        for ex in doc["examples"]:
            self.assertTrue(os.path.getsize(os.path.join(OUTPUT, ex["file"])) > 1000, ex)
        leftovers = [n for n in os.listdir(OUTPUT) if n.startswith(".tmp-")]
        self.assertEqual(leftovers, [])
        print("perception.json: %s" % json.dumps(dict(methods=m, height=doc["height"]), default=str)[:4000])


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description="rostest node of fusion.test")
    ap.add_argument("--output", default=OUTPUT, help="folder tree_fusion writes to (the launch's output arg)")
    args, _ = ap.parse_known_args(rospy.myargv(sys.argv)[1:])
    OUTPUT = args.output
    rostest.rosrun("orchard_bringup", "fusion", FusionCheck, sys.argv)
