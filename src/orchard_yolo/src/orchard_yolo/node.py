"""ROS node ``yolo_detector``: colour (+ aligned depth) images -> tree detections with heights.

A thin shell (STYLE.md points 1, 3, 9): reads parameters into the core's dataclasses, converts
messages (ros_conversions), calls ``detect`` and ``height.box_heights``, publishes. Every problem
of the input (wrong encoding, empty / tiny image, no camera_info, no depth, tf not available) or
of the model (file missing or refused) is logged once clearly and then throttled; the node keeps
running and serves what it can (detections without heights, or an annotated image saying that no
model is loaded).
"""
import argparse
import sys
import threading
import time

import numpy as np
import rospy
import tf2_ros
from orchard_msgs.msg import TreeArray, TreeDetection, TreeDetectionArray
from orchard_plumbing import messages
from orchard_plumbing.camera import PinholeCamera
from orchard_plumbing.rectify import StreamRectifier
from orchard_plumbing.node_params import fail_bad_parameter, read_private_params
from sensor_msgs.msg import CameraInfo, Image

from . import ros_conversions as rc
from .annotate import annotate
from .darknet_cfg import MODEL_NAMES, default_weights
from .detect import DetectorConfig, detect
from .height import HeightConfig, box_heights, scale_depth_to_image
from .node_params import YoloNodeParams
from .gate import GateTimeline
from .stamp_buffer import StampBuffer
from .tf_wait import TF_ERRORS, wait_for_transform, wait_wall

METHODS = {"yolov3-tiny": TreeDetection.METHOD_YOLOV3_TINY, "yolov3": TreeDetection.METHOD_YOLOV3}


class YoloDetectorNode:
    def __init__(self):
        p = read_private_params(YoloNodeParams, "yolo_detector")
        try:
            self.det_cfg = DetectorConfig.from_dict(p.detector, prefix="~detector/")
            self.height_cfg = HeightConfig.from_dict(p.height)
        except ValueError as exc:
            fail_bad_parameter("yolo_detector", exc)
        self.model_name = p.model
        self.weights = p.weights or default_weights(self.model_name)
        self.runtime = p.runtime
        self.int8_model = p.int8_model
        self.threads = p.threads
        self.maxpool_padding = p.maxpool_padding
        self.map_frame = p.map_frame
        self.use_depth = p.use_depth
        self.depth_max_age = p.depth_max_age
        self.depth_buffer = p.depth_buffer
        self.depth_wait = p.depth_wait
        self.image_queue = p.image_queue
        self.tf_timeout = p.tf_timeout
        self.min_image_side = p.min_image_side
        self.publish_annotated = p.publish_annotated
        self.throttle = p.log_throttle
        self.model_retry = p.model_retry
        # The mission's recording gate: frames it closes are not detected (no one counts them).
        self.gate_topic = p.gate_topic
        self.gate_wait = p.gate_wait
        self.gate = GateTimeline()
        self.gated_out = 0
        self.method = METHODS.get(self.model_name, self.model_name)

        self.lock = threading.Lock()
        self.runner, self.model_error, self.last_model_try = None, "not loaded yet", 0.0
        self.intr, self.info_frame = None, None
        # Raw colour and aligned depth with the lens's distortion (realsense-ros) are rectified into P.
        self.rectify = StreamRectifier()
        self.depths = StampBuffer(self.depth_buffer)
        self.tree_ids, self.tree_pos, self.trees_frame = None, None, None
        self.warned = set()

        # A long cache: a stepped bag may publish tf well past a frame still being detected.
        self.tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(120.0))
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.pub = rospy.Publisher("yolo/detections", TreeDetectionArray, queue_size=5)
        self.pub_depth = rospy.Publisher("yolo/detections_depth", TreeDetectionArray, queue_size=5)
        self.pub_image = rospy.Publisher("yolo/image_annotated", Image, queue_size=2)
        self._load_model()
        rospy.loginfo("[yolo_detector] model %s, weights %s, runtime %s, %d threads; detector %s; height %s; "
                      "map frame %s, depth %s" % (self.model_name, self.weights or "(none)", self.runtime,
                                                  self.threads, self.det_cfg.to_dict(), self.height_cfg.to_dict(),
                                                  self.map_frame, "on" if self.use_depth else "off"))
        rospy.Subscriber("camera/color/camera_info", CameraInfo, self._on_info, queue_size=1)
        rospy.Subscriber("trees/map", TreeArray, self._on_trees, queue_size=1)
        if self.use_depth:
            rospy.Subscriber("camera/aligned_depth_to_color/image_raw", Image, self._on_depth, queue_size=1,
                             buff_size=2 ** 24)
        if self.gate_topic:
            from orchard_msgs.msg import RecordingGate
            rospy.Subscriber(self.gate_topic, RecordingGate, self._on_gate, queue_size=20)
        rospy.Subscriber("camera/color/image_raw", Image, self._on_image, queue_size=self.image_queue,
                         buff_size=2 ** 24)

    # -- logging: once clearly, then throttled --------------------------------------------------
    def _problem(self, key, text, level="warn"):
        log = {"warn": (rospy.logwarn, rospy.logwarn_throttle), "error": (rospy.logerr, rospy.logerr_throttle)}[level]
        if key not in self.warned:
            self.warned.add(key)
            log[0]("[yolo_detector] " + text)
        else:
            log[1](self.throttle, "[yolo_detector] " + text)

    def _ok(self, key):
        self.warned.discard(key)

    # -- model -------------------------------------------------------------------------------
    def _load_model(self):
        from .export import make_runner
        self.last_model_try = time.time()
        try:
            if not self.weights:
                raise ValueError("no weights: ~weights is empty and the package ships none for %r" % self.model_name)
            cfg = self.model_name if self.model_name in MODEL_NAMES and not str(self.weights).endswith(".onnx") \
                else None
            if str(self.weights).endswith(".weights"):
                cfg = self.model_name
            runner, _ = make_runner(self.weights, cfg, self.runtime, self.threads, self.det_cfg.img_size,
                                    self.int8_model or None, maxpool_padding=self.maxpool_padding)
            self.runner, self.model_error = runner, None
            rospy.loginfo("[yolo_detector] loaded %s: runtime %s (%s) on %s"
                          % (self.weights, runner.runtime, runner.runtime_reason, runner.cpu.describe()))
            if runner.runtime_warning:
                rospy.logwarn("[yolo_detector] " + runner.runtime_warning)
        except Exception as exc:  # any failure: report, keep running
            self.runner = None
            self.model_error = "%s: %s" % (type(exc).__name__, exc)
            self._problem("model", "cannot load model %s (%s): %s; not detecting (retry every %.0f s)"
                          % (self.weights or "(none)", self.runtime, self.model_error, self.model_retry), "error")

    # -- inputs ------------------------------------------------------------------------------
    def _on_info(self, msg):
        try:
            intr = PinholeCamera.from_camera_info(msg)
            self.rectify.update(msg)
            self.intr, self.info_frame = intr, msg.header.frame_id
            self._ok("info")
        except ValueError as exc:
            self.intr = None
            self._problem("info", "camera_info unusable: %s" % exc)

    def _rectified(self, image, kind):
        """The image in the pinhole camera of camera_info's P: rectified where the lens has
        distortion and the image has camera_info's size (else as it came, with a warning)."""
        rectifier = self.rectify.rectifier
        if rectifier is None:
            return image
        if image.shape[:2] != (rectifier.height, rectifier.width):
            self._problem("rectify_size", "%s image %dx%d differs from camera_info %dx%d: not rectified"
                          % (kind, image.shape[1], image.shape[0], rectifier.width, rectifier.height))
            return image
        self._ok("rectify_size")
        return rectifier.color(image) if kind == "color" else rectifier.depth(image)

    def _on_trees(self, msg):
        trees = messages.trees_from_msg(msg)
        ids = np.array([t.id for t in trees], dtype=np.int64)
        pos = np.array([[t.x, t.y, t.z] for t in trees], dtype=np.float64).reshape(-1, 3)
        with self.lock:
            self.tree_ids, self.tree_pos, self.trees_frame = ids, pos, msg.header.frame_id or self.map_frame

    def _on_depth(self, msg):
        # Kept as it came: rectified when a colour image takes it (_depth_for), with the lens the
        # image is rectified with; a depth that arrived before the first camera_info would
        # otherwise stay unrectified beside a rectified image (another run: other positions).
        try:
            d = rc.depth_to_meters(msg)
        except rc.ImageError as exc:
            self._problem("depth_" + exc.kind, "aligned depth ignored: %s" % exc)
            return
        with self.lock:
            self.depths.add(msg.header.stamp.to_sec(), d)
        self._ok("depth_encoding")
        self._ok("depth_layout")

    def _depth_for(self, stamp, width, height):
        def nearest():
            with self.lock:
                return self.depths.nearest(stamp.to_sec(), self.depth_max_age)
        def settled():
            with self.lock:
                return self.depths.has_at_or_after(stamp.to_sec())
        # The image's own depth may still be on its way (its callback runs on another thread): wait
        # until a depth of its stamp or later is in, or the previous frame's, within max_age too,
        # would be taken (a played bag then gave other positions on another run).
        wait_wall(settled, self.depth_wait)
        d, age = nearest()
        if age is None:
            return None
        if d is None:
            self._problem("depth_age", "the nearest aligned depth is %.3f s from the colour image (> depth_max_age "
                          "%.3f s): not used" % (age, self.depth_max_age))
            return None
        return scale_depth_to_image(self._rectified(d, "depth"), width, height)

    def _T_camera_map(self, frame, stamp):
        with self.lock:
            ids, pos, tframe = self.tree_ids, self.tree_pos, self.trees_frame
        if ids is None or not len(ids):
            return None, None, None
        wait_for_transform(self.tf_buffer, frame, tframe, stamp, self.tf_timeout)
        try:
            t = self.tf_buffer.lookup_transform(frame, tframe, stamp)
        except TF_ERRORS as exc:
            self._problem("tf", "no transform %s -> %s at the image stamp %.3f (%s: %s): distance from depth instead"
                          % (tframe, frame, stamp.to_sec(), type(exc).__name__, str(exc).strip()))
            return None, None, None
        try:
            T = messages.matrix_from_transform_msg(t.transform)
        except ValueError as exc:
            self._problem("tf", "transform %s -> %s unusable (%s): distance from depth instead" % (tframe, frame, exc))
            return None, None, None
        self._ok("tf")
        return T, ids, pos

    def _on_gate(self, msg):
        with self.lock:
            self.gate.set(msg.header.stamp.to_sec(), msg.recording)

    def _gated_out(self, stamp):
        """Whether the recording gate closes the frame of ``stamp``. Without a gate heard of (a bag,
        a real camera) every frame is detected; a closed state waits up to ~gate_wait s of wall
        time for a switch that may still be on its way."""
        def decided():
            with self.lock:
                return self.gate.open_at(stamp) or self.gate.decided_at(stamp)
        with self.lock:
            if not self.gate.known:
                return False
        wait_wall(decided, self.gate_wait)
        with self.lock:
            return not self.gate.open_at(stamp)

    # -- the frame -----------------------------------------------------------------------------
    def _on_image(self, msg):
        if self.gate_topic and self._gated_out(msg.header.stamp.to_sec()):
            self.gated_out += 1
            rospy.logdebug_throttle(self.throttle, "[yolo_detector] %d frames outside the recording gate skipped"
                                    % self.gated_out)
            return
        t0 = time.time()
        try:
            rgb = self._rectified(rc.image_to_rgb(msg), "color")
        except rc.ImageError as exc:
            self._problem("image_" + exc.kind, "colour image ignored: %s" % exc, "error")
            return
        h, w = rgb.shape[:2]
        if min(h, w) < self.min_image_side:
            self._problem("tiny", "colour image %dx%d smaller than min_image_side %d: ignored"
                          % (w, h, self.min_image_side))
            return
        if self.runner is None:
            if time.time() - self.last_model_try > self.model_retry:
                self._load_model()
            if self.runner is None:
                self._problem("model", "no model loaded (%s): not detecting" % self.model_error, "error")
                if self.publish_annotated and self.pub_image.get_num_connections():
                    self.pub_image.publish(rc.rgb_to_image_msg(
                        annotate(rgb, np.zeros((0, 6)), [], banner="no model: %s" % self.model_error), msg.header))
                return
        intr = None if self.intr is None else self.intr.scaled(w, h)
        if intr is None:
            self._problem("info", "no camera_info on camera/color/camera_info yet: heights and positions are NaN")
        # The pose first, while tf around the image's stamp is fresh, then the detection.
        T, ids, pos = self._T_camera_map(msg.header.frame_id, msg.header.stamp) if intr is not None else (None,) * 3
        try:
            det = detect(self.runner, rgb, self.det_cfg)
        except Exception as exc:
            self._problem("detect", "detection failed: %s: %s" % (type(exc).__name__, exc), "error")
            return
        depth = self._depth_for(msg.header.stamp, w, h) if self.use_depth else None
        hs = [box_heights(d, intr, self.height_cfg, depth, T, ids, pos) for d in det]
        dt = time.time() - t0
        self.pub.publish(rc.detection_array_msg(msg.header, [rc.detection_msg(d, self.method, b) for d, b in
                                                             zip(det, hs)], dt))
        self.pub_depth.publish(rc.detection_array_msg(
            msg.header, [rc.detection_msg(d, self.method, b, use_depth_height=True) for d, b in zip(det, hs)], dt))
        if self.publish_annotated and self.pub_image.get_num_connections():
            self.pub_image.publish(rc.rgb_to_image_msg(annotate(rgb, det, hs), msg.header))


def main():
    argparse.ArgumentParser(
        prog="yolo_detector", description="YOLOv3 / YOLOv3-tiny on camera/color/image_raw (with the aligned depth and "
        "/trees/map for heights) -> yolo/detections, yolo/detections_depth, yolo/image_annotated. Run it with "
        "`roslaunch orchard_yolo yolo_detector.launch`; its parameters are in config/yolo_detector.yaml and the README."
    ).parse_args(rospy.myargv(sys.argv)[1:])
    rospy.init_node("yolo_detector")
    try:
        YoloDetectorNode()
    except ValueError as exc:   # a bad parameter: name it and stop
        rospy.logfatal("[yolo_detector] bad parameter: %s" % exc)
        return 2
    rospy.spin()
    return 0
