"""Rectification of a distorted image stream into the pinhole camera of its camera_info's P.

realsense-ros publishes the colour stream (and the depth aligned to it) as raw pixels with the
lens's distortion in camera_info D (plumb_bob). The Python consumers work on pinhole pixels
(orchard_plumbing.camera.PinholeCamera, which reads P): a ``Rectifier`` remaps the raw images
into that camera once per frame, with the maps of image_geometry's model (OpenCV's
initUndistortRectifyMap over K, D, R, P) built once per camera_info. Colour is interpolated;
depth takes the nearest pixel, so no depth is ever invented between a trunk and the row behind it.
The C++ consumers back-project raw depth pixels along their undistorted rays instead
(orchard_plumbing/depth_to_points.h).
"""
import math

import cv2
import numpy as np

SUPPORTED_MODELS = ("plumb_bob", "rational_polynomial")


def has_distortion(msg):
    """True when a sensor_msgs/CameraInfo holds a non-zero distortion coefficient."""
    return any(float(v) != 0.0 for v in (msg.D or ()))


class Rectifier:
    """Remaps raw images of one camera_info into its rectified pinhole camera (P)."""

    def __init__(self, msg):
        """ValueError names an unsupported distortion model or a non-finite coefficient."""
        from image_geometry import PinholeCameraModel
        if msg.distortion_model not in SUPPORTED_MODELS:
            raise ValueError("camera_info distortion model %r with non-zero D is not supported (%s)"
                             % (msg.distortion_model, ", ".join(SUPPORTED_MODELS)))
        if not all(math.isfinite(float(v)) for v in msg.D):
            raise ValueError("camera_info D holds a non-finite coefficient: %s" % list(msg.D))
        model = PinholeCameraModel()
        model.fromCameraInfo(msg)
        P = np.asarray(model.P, dtype=np.float64)
        new_k = P[:3, :3] if np.any(P) else np.asarray(model.K, dtype=np.float64)
        self.width, self.height = int(msg.width), int(msg.height)
        self.map_x, self.map_y = cv2.initUndistortRectifyMap(
            np.asarray(model.K, dtype=np.float64), np.asarray(model.D, dtype=np.float64).ravel(),
            np.asarray(model.R, dtype=np.float64), new_k, (self.width, self.height), cv2.CV_32FC1)

    @classmethod
    def for_camera_info(cls, msg):
        """A Rectifier where the camera_info has distortion, None where its pixels are a pinhole's."""
        return cls(msg) if has_distortion(msg) else None

    def _check(self, image):
        if image.shape[:2] != (self.height, self.width):
            raise ValueError("image is %dx%d, its camera_info %dx%d"
                             % (image.shape[1], image.shape[0], self.width, self.height))

    def color(self, image):
        """The rectified colour (or any intensity) image, bilinear; black where no raw pixel maps."""
        self._check(image)
        return cv2.remap(image, self.map_x, self.map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)

    def depth(self, image):
        """The rectified depth image, nearest pixel; 0 (invalid) where no raw pixel maps."""
        self._check(image)
        return cv2.remap(image, self.map_x, self.map_y, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT,
                         borderValue=0)


class StreamRectifier:
    """The Rectifier of a stream's latest camera_info, rebuilt only when the calibration changes
    (a camera publishes the same camera_info with every frame)."""

    def __init__(self):
        self._key, self.rectifier = None, None

    def update(self, msg):
        """Follows one camera_info; returns the Rectifier (None without distortion). ValueError as
        Rectifier, the previous one then no longer applies."""
        key = (int(msg.width), int(msg.height), msg.distortion_model, tuple(msg.D), tuple(msg.K), tuple(msg.R),
               tuple(msg.P))
        if key != self._key:
            self._key, self.rectifier = None, None
            self.rectifier = Rectifier.for_camera_info(msg)
            self._key = key
        return self.rectifier
