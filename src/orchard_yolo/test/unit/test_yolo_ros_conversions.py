"""Message conversions of the node, tested without a master: encodings, bad images, camera_info."""
import math

import numpy as np
import pytest
from sensor_msgs.msg import Image
from std_msgs.msg import Header

from orchard_yolo import ros_conversions as rc
from orchard_yolo.height import BoxHeight


def _img(arr, encoding, pad=0, bigendian=0):
    arr = np.ascontiguousarray(arr)
    h, w = arr.shape[:2]
    row = arr[0].nbytes
    m = Image(height=h, width=w, encoding=encoding, is_bigendian=bigendian, step=row + pad)
    m.data = b"".join(arr[r].tobytes() + b"\0" * pad for r in range(h))
    return m


RGB = np.arange(4 * 5 * 3, dtype=np.uint8).reshape(4, 5, 3)


@pytest.mark.parametrize("enc,arr", [("rgb8", RGB), ("bgr8", RGB[..., ::-1]), ("8UC3", RGB[..., ::-1]),
                                     ("rgba8", np.dstack([RGB, np.full((4, 5), 255, np.uint8)])),
                                     ("bgra8", np.dstack([RGB[..., ::-1], np.zeros((4, 5), np.uint8)]))])
def test_colour_encodings(enc, arr):
    assert np.array_equal(rc.image_to_rgb(_img(arr, enc)), RGB)
    assert np.array_equal(rc.image_to_rgb(_img(arr, enc, pad=3)), RGB)     # padded rows


def test_mono8_and_bad_images():
    g = RGB[..., 0]
    assert np.array_equal(rc.image_to_rgb(_img(g, "mono8")), np.dstack([g, g, g]))
    with pytest.raises(rc.ImageError, match="'yuv422' not supported"):
        rc.image_to_rgb(_img(RGB, "yuv422"))
    with pytest.raises(rc.ImageError, match="empty image"):
        rc.image_to_rgb(Image(encoding="rgb8", height=0, width=0))
    m = _img(RGB, "rgb8")
    m.data = m.data[:-5]
    with pytest.raises(rc.ImageError, match="data bytes"):
        rc.image_to_rgb(m)
    m = _img(RGB, "rgb8")
    m.step = 4
    with pytest.raises(rc.ImageError, match="step"):
        rc.image_to_rgb(m)


def test_depth_encodings():
    mm = np.array([[0, 1000], [2500, 65535]], dtype=np.uint16)
    d = rc.depth_to_meters(_img(mm, "16UC1"))
    assert math.isnan(d[0, 0]) and d[0, 1] == pytest.approx(1.0) and d[1, 0] == pytest.approx(2.5)
    d = rc.depth_to_meters(_img(mm.astype(">u2"), "16UC1", bigendian=1))
    assert d[1, 0] == pytest.approx(2.5)
    f = np.array([[0.0, 1.5], [np.nan, 3.0]], dtype=np.float32)
    d = rc.depth_to_meters(_img(f, "32FC1"))
    assert math.isnan(d[0, 0]) and math.isnan(d[1, 0]) and d[1, 1] == pytest.approx(3.0)
    with pytest.raises(rc.ImageError, match="depth encoding 'rgb8'"):
        rc.depth_to_meters(_img(RGB, "rgb8"))


def test_detection_messages():
    bh = BoxHeight(2.4, 3.0, "map", 2.2, 2.75, 7, (0.1, 0.2, 3.0), True, 0.8, 0.7)
    det = np.array([10, 20, 110, 420, 0.87, 0], np.float32)
    m = rc.detection_msg(det, "yolov3-tiny", bh)
    assert (m.method, m.tree_id, m.height, m.distance, m.width) == ("yolov3-tiny", 7, 2.4, 3.0, 0.8)
    assert (m.box_x_min, m.box_y_max) == (10.0, 420.0) and m.confidence == pytest.approx(0.87)
    m = rc.detection_msg(det, "yolov3-tiny", bh, use_depth_height=True)
    assert (m.height, m.distance) == (2.2, 2.75) and m.position.z == pytest.approx(2.75)
    arr = rc.detection_array_msg(Header(frame_id="camera_color_optical_frame"), [m], 0.03)
    assert arr.header.frame_id == "camera_color_optical_frame" and len(arr.detections) == 1
    out = rc.rgb_to_image_msg(RGB, Header())
    assert np.array_equal(rc.image_to_rgb(out), RGB)
