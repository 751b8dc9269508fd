"""Rectification of raw (distorted) colour and depth into the camera_info's pinhole camera."""
import cv2
import numpy as np
import pytest

from orchard_plumbing.camera import PinholeCamera
from orchard_plumbing.rectify import Rectifier, StreamRectifier, has_distortion

CAM = PinholeCamera.from_fov(160, 120, 54.5, 42.0)
D = [0.12, -0.3, 0.002, -0.001, 0.2]


def test_each_rectified_pixel_comes_from_the_raw_pixel_on_its_ray():
    raw = np.arange(CAM.width * CAM.height, dtype=np.float32).reshape(CAM.height, CAM.width) + 1.0
    rect = Rectifier(CAM.camera_info("c", D=D)).depth(raw)
    ok = rect > 0
    assert ok.mean() > 0.9
    src = (rect[ok] - 1.0).astype(np.int64)
    src_uv = np.stack([src % CAM.width, src // CAM.width], axis=1).astype(np.float64)
    rays = cv2.undistortPoints(src_uv.reshape(-1, 1, 2), CAM.K, np.array(D), P=CAM.K).reshape(-1, 2)
    v, u = np.nonzero(ok)
    # Nearest pixel: the raw pixel's undistorted position is within a pixel of where it landed.
    assert np.max(np.hypot(rays[:, 0] - u, rays[:, 1] - v)) < 1.0
    assert not np.array_equal(rect, raw)


def test_colour_is_interpolated_and_sizes_are_checked():
    r = Rectifier(CAM.camera_info("c", D=D))
    rgb = np.full((CAM.height, CAM.width, 3), 200, np.uint8)
    out = r.color(rgb)
    assert out.shape == rgb.shape and out[CAM.height // 2, CAM.width // 2].tolist() == [200, 200, 200]
    with pytest.raises(ValueError, match="camera_info 160x120"):
        r.color(np.zeros((10, 10, 3), np.uint8))


def test_no_distortion_no_rectifier_and_unsupported_models_named():
    info = CAM.camera_info("c")
    assert not has_distortion(info) and Rectifier.for_camera_info(info) is None
    info = CAM.camera_info("c", D=D)
    info.distortion_model = "equidistant"
    with pytest.raises(ValueError, match="'equidistant'"):
        Rectifier(info)
    info = CAM.camera_info("c", D=[0.1, float("inf"), 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="non-finite"):
        Rectifier(info)


def test_the_stream_rectifier_is_rebuilt_only_when_the_calibration_changes():
    s = StreamRectifier()
    first = s.update(CAM.camera_info("c", D=D))
    assert first is not None and s.update(CAM.camera_info("c", D=D)) is first
    assert s.update(CAM.camera_info("c", D=[0.1, 0, 0, 0, 0])) is not first
    assert s.update(CAM.camera_info("c")) is None
