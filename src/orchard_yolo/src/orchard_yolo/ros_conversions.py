"""ROS message <-> NumPy conversions of the detector node (pure functions: no rospy, no master).

Images follow realsense-ros: colour ``rgb8`` (also accepted: bgr8, rgba8, bgra8, mono8 and 8UC3
read as bgr8, as OpenCV writes it), aligned depth ``16UC1`` in millimetres (0 = no depth; also
``mono16``) or ``32FC1`` in metres. Anything else raises ``ImageError`` naming the encoding.
"""
import math

import numpy as np
from geometry_msgs.msg import Point
from orchard_msgs.msg import TreeDetection, TreeDetectionArray
from sensor_msgs.msg import Image


COLOR_ENCODINGS = ("rgb8", "bgr8", "rgba8", "bgra8", "mono8", "8UC3")
DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")
_CHANNELS = {"rgb8": 3, "bgr8": 3, "8UC3": 3, "rgba8": 4, "bgra8": 4, "mono8": 1}


class ImageError(ValueError):
    """An Image message the detector cannot use; the message says why, ``kind`` is "encoding" (not
    supported) or "layout" (empty, step or data size inconsistent)."""

    def __init__(self, text, kind="layout"):
        super().__init__(text)
        self.kind = kind


def _check_layout(msg, bytes_per_pixel):
    if msg.height == 0 or msg.width == 0:
        raise ImageError("empty image (%dx%d)" % (msg.width, msg.height))
    row = msg.width * bytes_per_pixel
    if msg.step < row:
        raise ImageError("step %d < width %d x %d bytes" % (msg.step, msg.width, bytes_per_pixel))
    if len(msg.data) < msg.step * (msg.height - 1) + row:
        raise ImageError("%d data bytes, %dx%d %s with step %d needs %d" % (
            len(msg.data), msg.width, msg.height, msg.encoding, msg.step, msg.step * msg.height))


def _rows(msg, kind, channels):
    """(H, W[, C]) array of the message's pixels; kind 'u1' | 'u2' | 'f4' (byte order from the message)."""
    dtype = np.dtype((">" if msg.is_bigendian else "<") + kind)
    row = msg.width * channels * dtype.itemsize
    raw = np.frombuffer(bytes(msg.data), dtype=np.uint8)
    rows = np.stack([raw[r * msg.step:r * msg.step + row] for r in range(msg.height)]) if msg.step != row \
        else raw[:row * msg.height].reshape(msg.height, row)
    arr = rows.view(dtype).astype(dtype.newbyteorder("="), copy=False)
    return arr.reshape(msg.height, msg.width, channels) if channels > 1 else arr.reshape(msg.height, msg.width)


def image_to_rgb(msg):
    """RGB uint8 (H, W, 3) of a colour sensor_msgs/Image."""
    enc = msg.encoding
    if enc not in _CHANNELS:
        raise ImageError("colour encoding %r not supported (supported: %s)" % (enc, ", ".join(COLOR_ENCODINGS)),
                         "encoding")
    c = _CHANNELS[enc]
    _check_layout(msg, c)
    a = _rows(msg, "u1", c)
    if enc == "rgb8":
        return a
    if enc in ("bgr8", "8UC3"):
        return np.ascontiguousarray(a[..., ::-1])
    if enc == "rgba8":
        return np.ascontiguousarray(a[..., :3])
    if enc == "bgra8":
        return np.ascontiguousarray(a[..., 2::-1])
    return np.repeat(a[..., None], 3, axis=2)   # mono8


def depth_to_meters(msg):
    """Float32 depth (H, W) in metres, NaN where invalid, of a 16UC1 / mono16 (mm) or 32FC1 (m) Image."""
    enc = msg.encoding
    if enc in ("16UC1", "mono16"):
        _check_layout(msg, 2)
        d = _rows(msg, "u2", 1).astype(np.float32) * 0.001
        d[d <= 0] = np.nan
        return d
    if enc == "32FC1":
        _check_layout(msg, 4)
        d = _rows(msg, "f4", 1).astype(np.float32)
        d[~(d > 0)] = np.nan
        return d
    raise ImageError("depth encoding %r not supported (supported: %s)" % (enc, ", ".join(DEPTH_ENCODINGS)),
                     "encoding")


def rgb_to_image_msg(rgb, header):
    """sensor_msgs/Image rgb8 of an RGB uint8 array, with the given header."""
    rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
    msg = Image()
    msg.header = header
    msg.height, msg.width = rgb.shape[:2]
    msg.encoding = "rgb8"
    msg.is_bigendian = 0
    msg.step = msg.width * 3
    msg.data = rgb.tobytes()
    return msg


def detection_msg(det, method, bh, use_depth_height=False):
    """orchard_msgs/TreeDetection of one N x 6 row and its height.BoxHeight.

    use_depth_height: fill height / distance with the stem-depth estimate instead of the paper's."""
    m = TreeDetection()
    m.method = method
    m.confidence = float(det[4])
    m.box_x_min, m.box_y_min, m.box_x_max, m.box_y_max = (float(v) for v in det[:4])
    if use_depth_height:
        m.height, m.distance, m.width = bh.height_depth, bh.distance_depth, bh.width_depth
        d = bh.distance_depth
        x, y, z = bh.position
        if math.isfinite(d) and math.isfinite(bh.distance_paper) and bh.distance_paper > 0:
            s = d / bh.distance_paper
            x, y, z = x * s, y * s, z * s
        elif not math.isfinite(d):
            x = y = z = float("nan")
        m.position = Point(x, y, z)
    else:
        m.height, m.distance, m.width = bh.height_paper, bh.distance_paper, bh.width_paper
        m.position = Point(*bh.position)
    m.trunk_diameter = float("nan")
    m.point_count = 0
    m.tree_id = int(bh.tree_id)
    return m


def detection_array_msg(header, detections, processing_time):
    msg = TreeDetectionArray()
    msg.header = header
    msg.detections = list(detections)
    msg.processing_time = float(processing_time)
    return msg
