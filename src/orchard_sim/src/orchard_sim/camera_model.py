"""Geometry of the simulated Intel RealSense D435i: stream settings, pinhole intrinsics, frames.

Conventions (REP-103/105, realsense-ros):

* ``map``: x east, y north, z up. ``base_link``: x forward, y left, z up.
* ``camera_link``: x forward, y left, z up; the depth optical frame sits at its origin and the
  colour optical frame ``color_offset_y`` (0.015 m) along +y, as on the D435i.
* optical frames (``camera_depth_optical_frame``, ``camera_color_optical_frame``): z forward,
  x right, y down; ``R_LINK_OPTICAL`` maps optical axes into camera_link.
* gimbal pitch: rotation of camera_link about base_link y, positive = looking down,
  pi/2 = straight down.
* pixels and intrinsics: orchard_plumbing.camera (image_geometry's pixel-centre convention).
* transforms are 4x4 numpy arrays ``T_parent_child`` mapping child-frame points into parent.
"""
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from orchard_plumbing.camera import PinholeCamera
from orchard_plumbing.params import ConfigError, check_range, dataclass_from_dict
from orchard_plumbing.transforms import transform as _transform

from .depth_noise import DepthNoiseConfig

# Optical frame axes expressed in camera_link: x_opt = -y_link, y_opt = -z_link, z_opt = x_link.
R_LINK_OPTICAL = np.array([[0.0, 0.0, 1.0],
                           [-1.0, 0.0, 0.0],
                           [0.0, -1.0, 0.0]])

# Resolutions the D435i offers for each stream (realsense-ros names width x height).
DEPTH_RESOLUTIONS = ((1280, 720), (848, 480), (640, 480))
COLOR_RESOLUTIONS = ((1280, 720), (640, 480))

# The D435i's (hfov, vfov) in degrees per stream and resolution: 640x480 is a 4:3 crop of the
# 16:9 sensor, so its horizontal FOV is narrower (2 atan(640/848 tan 43.5 deg), same for colour).
D435I_FOV_DEG = {
    ("depth", 1280, 720): (87.0, 58.0), ("depth", 848, 480): (87.0, 58.0),
    ("depth", 640, 480): (71.2, 58.0),
    ("color", 1280, 720): (69.0, 42.0), ("color", 640, 480): (54.5, 42.0),
}


@dataclass
class StreamConfig:
    """One image stream: resolution (px), field of view (deg) and frame rate (Hz)."""
    width: int = 1280
    height: int = 720
    hfov_deg: float = 87.0
    vfov_deg: float = 58.0
    fps: float = 15.0

    def validate(self, prefix="stream/", resolutions=None):
        if resolutions is not None and (self.width, self.height) not in resolutions:
            raise ConfigError(prefix + "width", "%sx%s" % (self.width, self.height),
                              "one of " + ", ".join("%dx%d" % r for r in resolutions))
        check_range(prefix + "hfov_deg", self.hfov_deg, 10.0, 120.0)
        check_range(prefix + "vfov_deg", self.vfov_deg, 10.0, 120.0)
        check_range(prefix + "fps", self.fps, 0.5, 90.0)
        # Why: a 4:3 resolution with the 16:9 FOV would give non-square pixels, which no real
        # D435i stream has; tell the user the FOV that fits.
        intr = PinholeCamera.from_fov(self.width, self.height, self.hfov_deg, self.vfov_deg)
        if not 0.9 <= intr.fx / intr.fy <= 1.1:
            fitting = 2.0 * math.degrees(math.atan(self.width / self.height
                                                   * math.tan(math.radians(self.vfov_deg) / 2.0)))
            raise ConfigError(prefix + "hfov_deg", self.hfov_deg,
                              "a FOV giving square pixels (fx/fy in [0.9, 1.1]) at %dx%d with "
                              "vfov %.1f: about %.1f deg" % (self.width, self.height,
                                                             self.vfov_deg, fitting))

    def intrinsics(self):
        return PinholeCamera.from_fov(self.width, self.height, self.hfov_deg, self.vfov_deg)


def _default_depth():
    # D435i depth (stereo) stream: 87 x 58 deg; the paper recorded depth at 1280x720 (sec. 5).
    return StreamConfig(1280, 720, 87.0, 58.0, 15.0)


def _default_color():
    # D435i RGB stream: 69 x 42 deg.
    return StreamConfig(1280, 720, 69.0, 42.0, 15.0)


@dataclass
class CameraConfig:
    """The simulated D435i (``config/camera.yaml``); lengths in m."""
    depth: StreamConfig = field(default_factory=_default_depth)
    color: StreamConfig = field(default_factory=_default_color)
    depth_min: float = 0.28            # closest valid depth (D435i min-Z at 1280x720)
    depth_max: float = 3.0             # farthest depth published: the paper's 3 m limit (sec. 9)
    color_offset_y: float = 0.015      # colour optical centre along +y of camera_link
    mount_x: float = 0.1               # camera_link origin in base_link (gimbal pivot)
    mount_z: float = -0.05
    publish_cloud: bool = True         # /camera/depth/color/points
    publish_aligned_depth: bool = True  # /camera/aligned_depth_to_color/image_raw
    # plumb_bob k1 k2 p1 p2 k3 of the colour lens (raw colour and aligned depth, camera_info D)
    color_distortion: list = field(default_factory=lambda: [0.0] * 5)
    noise: DepthNoiseConfig = field(default_factory=DepthNoiseConfig)

    def __post_init__(self):
        self.validate()

    def validate(self):
        self.depth.validate("camera/depth/", DEPTH_RESOLUTIONS)
        self.color.validate("camera/color/", COLOR_RESOLUTIONS)
        check_range("camera/depth_min", self.depth_min, 0.1, 1.0)
        check_range("camera/depth_max", self.depth_max, self.depth_min, 10.0, low_open=True)
        check_range("camera/color_offset_y", self.color_offset_y, -0.1, 0.1)
        check_range("camera/mount_x", self.mount_x, -1.0, 1.0)
        check_range("camera/mount_z", self.mount_z, -1.0, 1.0)
        for name in ("publish_cloud", "publish_aligned_depth"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError("camera/" + name, getattr(self, name), "true or false")
        d = self.color_distortion
        if (not isinstance(d, (list, tuple)) or len(d) != 5
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and abs(v) <= 2.0 for v in d)):
            raise ConfigError("camera/color_distortion", d, "5 numbers k1 k2 p1 p2 k3, each within [-2, 2]")
        self.color_distortion = [float(v) for v in d]
        self.noise.validate("camera/noise/")

    @classmethod
    def from_dict(cls, values):
        """CameraConfig from a (YAML / rosparam) dict; nested dicts for depth, color, noise.

        Missing keys keep their defaults, unknown keys raise ConfigError naming them.
        """
        values = dict(values or {})
        nested = {"depth": _default_depth(), "color": _default_color()}
        for name, default in nested.items():
            if name in values:
                sub = values[name]
                if not isinstance(sub, dict):
                    raise ConfigError("camera/" + name, sub, "a mapping of StreamConfig keys")
                merged = asdict(default)
                # Why: a resolution given without a FOV gets the D435i's FOV at that resolution.
                fov = D435I_FOV_DEG.get((name, sub.get("width", default.width),
                                         sub.get("height", default.height)))
                if fov is not None:
                    merged["hfov_deg"], merged["vfov_deg"] = fov
                merged.update(sub)
                values[name] = dataclass_from_dict(StreamConfig, merged, prefix="camera/%s/" % name)
        if "noise" in values:
            if not isinstance(values["noise"], dict):
                raise ConfigError("camera/noise", values["noise"], "a mapping of DepthNoiseConfig keys")
            values["noise"] = DepthNoiseConfig.from_dict(values["noise"], prefix="camera/noise/")
        return dataclass_from_dict(cls, values, prefix="camera/")

    def to_dict(self):
        return asdict(self)

    def depth_intrinsics(self):
        return self.depth.intrinsics()

    def color_intrinsics(self):
        return self.color.intrinsics()


def _rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def T_map_base(x, y, z, yaw):
    """base_link in map: position (m) and yaw (rad, counter-clockwise from east); no roll/pitch."""
    return _transform(_rot_z(yaw), (x, y, z))


def T_base_camera_link(gimbal_pitch, cfg):
    """camera_link in base_link: at (mount_x, 0, mount_z), pitched down by gimbal_pitch (rad)."""
    # Why R_y(+pitch): it turns +x towards -z, i.e. positive pitch looks down (REP-103 right hand).
    return _transform(_rot_y(gimbal_pitch), (cfg.mount_x, 0.0, cfg.mount_z))


def T_link_color_optical(cfg):
    return _transform(R_LINK_OPTICAL, (0.0, cfg.color_offset_y, 0.0))


def T_link_depth_optical():
    return _transform(R_LINK_OPTICAL, (0.0, 0.0, 0.0))


def T_map_optical(x, y, z, yaw, gimbal_pitch, cfg, stream="depth"):
    """Optical frame of ``stream`` ('depth' or 'color') in map, for a drone pose and gimbal pitch."""
    if stream == "depth":
        T_link_opt = T_link_depth_optical()
    elif stream == "color":
        T_link_opt = T_link_color_optical(cfg)
    else:
        raise ValueError("stream must be 'depth' or 'color', not %r" % (stream,))
    return T_map_base(x, y, z, yaw) @ T_base_camera_link(gimbal_pitch, cfg) @ T_link_opt

