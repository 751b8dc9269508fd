#!/usr/bin/env python3
"""rostest of yolo_node.test: publishes test/data/leafy_frame.jpg as a camera stream."""
import math
import os
import sys
import threading
import time
import unittest

import cv2
import numpy as np
import rospy
import rostest
from orchard_msgs.msg import TreeDetectionArray
from sensor_msgs.msg import CameraInfo, Image

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "src"))
from orchard_yolo.boxes import box_iou  # noqa: E402
from orchard_yolo.ros_conversions import rgb_to_image_msg  # noqa: E402

DATA = os.path.join(HERE, "..", "data")
FRAME = "camera_color_optical_frame"
# D435i 1280x720 colour intrinsics resized to 416x416 (test/data/README.md)
FX, FY, CX, CY = 931.2057783503649 * 416 / 1280, 937.8320632897686 * 416 / 720, 639.5 * 416 / 1280, 359.5 * 416 / 720
DEPTH_M = 3.0


class Collector:
    def __init__(self, topic, cls):
        self.msgs, self.lock = [], threading.Lock()
        self.sub = rospy.Subscriber(topic, cls, self._cb, queue_size=20)

    def _cb(self, m):
        with self.lock:
            self.msgs.append(m)

    def wait(self, pred, timeout, tick=None):
        end = time.time() + timeout
        while time.time() < end and not rospy.is_shutdown():
            if tick:
                tick()
            with self.lock:
                for m in self.msgs:
                    if pred(m):
                        return m
            time.sleep(0.5)
        return None


class YoloNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("yolo_node_check")
        bgr = cv2.imread(os.path.join(DATA, "leafy_frame.jpg"))
        cls.rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        lab = np.loadtxt(os.path.join(DATA, "leafy_frame.txt")).reshape(-1, 5)
        s = 416.0
        cls.truth = np.stack([(lab[:, 1] - lab[:, 3] / 2) * s, (lab[:, 2] - lab[:, 4] / 2) * s,
                              (lab[:, 1] + lab[:, 3] / 2) * s, (lab[:, 2] + lab[:, 4] / 2) * s], 1)
        cls.pub_img = rospy.Publisher("camera/color/image_raw", Image, queue_size=2)
        cls.pub_info = rospy.Publisher("camera/color/camera_info", CameraInfo, queue_size=2, latch=True)
        cls.pub_depth = rospy.Publisher("camera/aligned_depth_to_color/image_raw", Image, queue_size=2)
        cls.pub_broken = rospy.Publisher("broken/camera/color/image_raw", Image, queue_size=2)
        cls.dets = Collector("yolo/detections", TreeDetectionArray)
        cls.dets_depth = Collector("yolo/detections_depth", TreeDetectionArray)
        cls.annotated = Collector("yolo/image_annotated", Image)
        cls.broken_annotated = Collector("broken/yolo/image_annotated", Image)
        cls.broken_dets = Collector("broken/yolo/detections", TreeDetectionArray)
        cls.seq = 0

    def _image(self, stamp):
        msg = rgb_to_image_msg(self.rgb, rospy.Header(stamp=stamp, frame_id=FRAME))
        return msg

    def _publish(self, info=False, depth=False):
        stamp = rospy.Time.now()
        self.seq += 1
        if info:
            ci = CameraInfo(width=416, height=416)
            ci.header.frame_id, ci.header.stamp = FRAME, stamp
            ci.K = [FX, 0, CX, 0, FY, CY, 0, 0, 1]
            self.pub_info.publish(ci)
        if depth:
            # the labelled trees at DEPTH_M, no return (0) elsewhere: sky above them, so a box
            # is seen ending where its tree does (height/above_*)
            d = np.zeros((416, 416), np.uint16)
            for x1, y1, x2, y2 in self.truth:
                d[max(0, int(y1)):int(np.ceil(y2)), max(0, int(x1)):int(np.ceil(x2))] = int(DEPTH_M * 1000)
            m = Image(height=416, width=416, encoding="16UC1", step=832, data=d.tobytes())
            m.header.stamp, m.header.frame_id = stamp, FRAME
            self.pub_depth.publish(m)
            time.sleep(0.05)
        self.pub_img.publish(self._image(stamp))
        return stamp

    def _bad_inputs(self):
        """Wrong encoding, tiny, empty and truncated images (the node keeps queue 1: one at a time)."""
        tiny = rgb_to_image_msg(np.zeros((8, 8, 3), np.uint8), rospy.Header(stamp=rospy.Time.now(), frame_id=FRAME))
        short = rgb_to_image_msg(self.rgb, rospy.Header(stamp=rospy.Time.now(), frame_id=FRAME))
        short.data = short.data[:1000]
        for m in (Image(height=4, width=4, encoding="yuv422", step=8, data=bytes(32)), tiny,
                  Image(height=0, width=0, encoding="rgb8", step=0, data=b""), short):
            self.pub_img.publish(m)
            time.sleep(0.3)

    def test_detections_heights_and_robustness(self):
        # 1. bad input first: the node must survive it, then detect without camera_info (heights NaN)
        end = time.time() + 30
        while self.pub_img.get_num_connections() == 0 and time.time() < end:
            time.sleep(0.2)
        self._bad_inputs()
        msg = self.dets.wait(lambda m: len(m.detections) > 0, 150, tick=self._publish)
        self.assertIsNotNone(msg, "no TreeDetectionArray with detections on /yolo/detections")
        self.assertEqual(msg.header.frame_id, FRAME)
        d0 = msg.detections[0]
        self.assertEqual(d0.method, "yolov3-tiny")
        self.assertTrue(all(math.isnan(d.height) for d in msg.detections), "heights without camera_info")
        boxes = np.array([[d.box_x_min, d.box_y_min, d.box_x_max, d.box_y_max] for d in msg.detections])
        best = box_iou(boxes, self.truth).max(axis=1)
        self.assertGreaterEqual(int((best >= 0.5).sum()), 1, "no detection matches a labelled tree: %s" % best)
        # 2. with camera_info and aligned depth: heights of whole boxes = box height x depth / fy
        start = rospy.Time.now()
        self._bad_inputs()
        msg = self.dets.wait(lambda m: m.header.stamp > start and any(math.isfinite(d.height) for d in m.detections),
                             60, tick=lambda: self._publish(info=True, depth=True))
        self.assertIsNotNone(msg, "no finite height with camera_info and depth")
        for d in msg.detections:
            if math.isfinite(d.height):
                self.assertAlmostEqual(d.height, (d.box_y_max - d.box_y_min) * DEPTH_M / FY, places=3)
                self.assertAlmostEqual(d.distance, DEPTH_M, places=3)
        dd = self.dets_depth.wait(lambda m: m.header.stamp == msg.header.stamp, 10)
        self.assertIsNotNone(dd, "no /yolo/detections_depth for the same frame")
        self.assertEqual(len(dd.detections), len(msg.detections))
        img = self.annotated.wait(lambda m: True, 10, tick=lambda: self._publish(info=True, depth=True))
        self.assertIsNotNone(img, "no annotated image")
        self.assertEqual((img.width, img.height, img.encoding), (416, 416, "rgb8"))

    def test_unloadable_model_keeps_node_alive(self):
        def tick():
            self.pub_broken.publish(self._image(rospy.Time.now()))
        img = self.broken_annotated.wait(lambda m: True, 150, tick=tick)
        self.assertIsNotNone(img, "the detector with a missing model file did not keep serving")
        self.assertEqual(len(self.broken_dets.msgs), 0, "detections published without a model")


if __name__ == "__main__":
    rostest.rosrun("orchard_yolo", "yolo_node", YoloNodeTest)
