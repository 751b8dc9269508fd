"""The pinhole camera of every package, on image_geometry's PinholeCameraModel (ROS-free use).

One pixel convention for the workspace, image_geometry's and OpenCV's: the centre of pixel
(col, row) is at (u, v) = (col, row), so an image of width W spans u in [-0.5, W - 0.5] and
``cx = (W - 1) / 2`` puts the optical axis in its middle. Boxes (orchard_msgs/TreeDetection,
the simulator's truth boxes, YOLO's output) are in pixel-edge coordinates instead: a box that
covers columns c0..c1 spans x in [c0, c1 + 1], i.e. edge = centre + 0.5 (``EDGE_OFFSET``).
``project`` gives centres; ``project_edges`` gives the coordinates a box is compared with.
"""
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

EDGE_OFFSET = 0.5   # px: pixel-edge coordinate of a pixel centre minus its centre coordinate


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics of one rectified image stream (no distortion): size in px, focal lengths and
    principal point in px (pixel-centre convention)."""
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_fov(cls, width, height, hfov_deg, vfov_deg):
        """The camera whose fields of view (deg) span the image's outer pixel edges."""
        # Why W / 2: the FOV spans the outer pixel edges, u = -0.5 .. W - 0.5.
        fx = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
        fy = (height / 2.0) / math.tan(math.radians(vfov_deg) / 2.0)
        return cls(int(width), int(height), fx, fy, (width - 1) / 2.0, (height - 1) / 2.0)

    @classmethod
    def from_camera_info(cls, msg):
        """The camera of a sensor_msgs/CameraInfo, read by image_geometry (its projection matrix P
        where set, as image_geometry projects with; K where P is unset, as a bare recording may
        give). ValueError names what is missing or unusable."""
        from image_geometry import PinholeCameraModel
        width, height = int(msg.width), int(msg.height)
        if width <= 0 or height <= 0:
            raise ValueError("camera_info has no image size (%dx%d)" % (width, height))
        K, P = [float(v) for v in msg.K], [float(v) for v in msg.P]
        if len(K) != 9 or not any(K):
            raise ValueError("camera_info K is unset (all zero): the camera is not calibrated")
        model = PinholeCameraModel()
        model.fromCameraInfo(msg)
        if len(P) == 12 and any(P):
            fx, fy, cx, cy = model.fx(), model.fy(), model.cx(), model.cy()
        else:
            fx, fy, cx, cy = K[0], K[4], K[2], K[5]
        if not all(math.isfinite(v) for v in (fx, fy, cx, cy)) or fx <= 0 or fy <= 0:
            raise ValueError("camera_info focal lengths fx=%r fy=%r are not positive" % (fx, fy))
        return cls(width, height, float(fx), float(fy), float(cx), float(cy))

    @classmethod
    def from_fields(cls, fields):
        """The camera of a mapping with width, height, fx, fy, cx, cy (a frame record's JSON);
        ValueError naming a missing or non-numeric one."""
        try:
            return cls(int(fields["width"]), int(fields["height"]), float(fields["fx"]), float(fields["fy"]),
                       float(fields["cx"]), float(fields["cy"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError("camera intrinsics need numeric width, height, fx, fy, cx, cy: %s" % exc)

    def fields(self):
        """{width, height, fx, fy, cx, cy}: the inverse of ``from_fields``, for JSON records."""
        return {"width": self.width, "height": self.height, "fx": self.fx, "fy": self.fy, "cx": self.cx,
                "cy": self.cy}

    @property
    def K(self):
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def hfov_deg(self):
        return 2.0 * math.degrees(math.atan(self.width / 2.0 / self.fx))

    @property
    def vfov_deg(self):
        return 2.0 * math.degrees(math.atan(self.height / 2.0 / self.fy))

    def scaled(self, width, height):
        """The same camera for the image resized to width x height: the pixel edges scale, so
        centres move by the half-pixel difference."""
        sx, sy = width / float(self.width), height / float(self.height)
        return PinholeCamera(int(width), int(height), self.fx * sx, self.fy * sy,
                             (self.cx + EDGE_OFFSET) * sx - EDGE_OFFSET, (self.cy + EDGE_OFFSET) * sy - EDGE_OFFSET)

    def camera_info_fields(self, D=None):
        """Fields of sensor_msgs/CameraInfo (plumb_bob, row-major lists): distortion D (k1 k2 p1 p2 k3)
        of raw pixels whose pinhole camera this is, none by default."""
        return {
            "width": self.width, "height": self.height, "distortion_model": "plumb_bob",
            "D": [0.0] * 5 if D is None else [float(v) for v in D],
            "K": [self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0],
            "R": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            "P": [self.fx, 0.0, self.cx, 0.0, 0.0, self.fy, self.cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        }

    def camera_info(self, frame_id="", stamp=None, D=None):
        """This camera as a sensor_msgs/CameraInfo (with distortion D, as camera_info_fields)."""
        from sensor_msgs.msg import CameraInfo
        msg = CameraInfo()
        for name, value in self.camera_info_fields(D).items():
            setattr(msg, name, value)
        msg.header.frame_id = frame_id
        if stamp is not None:
            msg.header.stamp = stamp
        return msg

    def project(self, points_optical):
        """Pinhole projection of (N, 3) optical-frame points: (uv (N, 2) pixel centres, z (N,));
        NaN where z <= 0. image_geometry's project3dToPixel, vectorised."""
        p = np.asarray(points_optical, dtype=np.float64).reshape(-1, 3)
        z = p[:, 2]
        uv = np.full((len(p), 2), np.nan)
        front = z > 0
        uv[front, 0] = self.fx * p[front, 0] / z[front] + self.cx
        uv[front, 1] = self.fy * p[front, 1] / z[front] + self.cy
        return uv, z.copy()

    def project_edges(self, points_optical):
        """As ``project``, in the pixel-edge coordinates of boxes."""
        uv, z = self.project(points_optical)
        return uv + EDGE_OFFSET, z


@lru_cache(maxsize=8)
def pixel_rays(cam):
    """(H*W, 3) float32 ray directions in the optical frame through pixel centres, row-major, z = 1.

    Cached per camera (read-only array): a ray cast's t along such a ray is the optical z.
    """
    xr, yr = ray_slopes(cam)
    rays = np.empty((cam.height, cam.width, 3), dtype=np.float32)
    rays[..., 0] = xr[None, :]
    rays[..., 1] = yr[:, None]
    rays[..., 2] = 1.0
    rays = rays.reshape(-1, 3)
    rays.setflags(write=False)
    return rays


def ray_slopes(cam):
    """x / z of each column and y / z of each row through the pixel centres (float32)."""
    xr = ((np.arange(cam.width, dtype=np.float64) - cam.cx) / cam.fx).astype(np.float32)
    yr = ((np.arange(cam.height, dtype=np.float64) - cam.cy) / cam.fy).astype(np.float32)
    return xr, yr


def depth_to_points(depth_m, cam, depth_min=0.0, depth_max=math.inf):
    """(H, W, 3) float32 optical-frame points of a depth image in metres (optical z per pixel):
    x = (u - cx) / fx * z, y = (v - cy) / fy * z (ray slopes rounded to float32, then times the
    float32 depth), all NaN where z is not a positive finite number within [depth_min, depth_max]. The one depth-to-points routine of the Python packages; the C++
    side's depth_image_proc::convert computes the same."""
    z = np.asarray(depth_m, dtype=np.float32)
    if z.shape != (cam.height, cam.width):
        raise ValueError("depth image is %s, the camera %dx%d" % ("x".join(map(str, z.shape[::-1])),
                                                                  cam.width, cam.height))
    xr, yr = ray_slopes(cam)
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(z) & (z > 0.0) & (z >= depth_min) & (z <= depth_max)
    zz = np.where(valid, z, np.float32(np.nan))
    out = np.empty(z.shape + (3,), dtype=np.float32)
    out[..., 0] = xr[None, :] * zz
    out[..., 1] = yr[:, None] * zz
    out[..., 2] = zz
    return out
