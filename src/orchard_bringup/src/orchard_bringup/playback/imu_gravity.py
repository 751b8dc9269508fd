"""The camera's pitch and roll from the accelerometer of a D435i recording (ROS-free).

A bag without tf places the camera at a fixed pose (camera_pose.py); where it holds the D435i's
accelerometer (realsense-ros /camera/accel/sample, sensor_msgs/Imu in camera_accel_optical_frame:
x right, y down, z forward like every optical frame), the mean specific force of the first
samples points up (at rest it is the reaction to gravity), and gives the camera's pitch and roll,
so heights are measured along gravity however the camera was held. A camera that moved or shook
reads far from 1 g, or its samples scatter: refused with the reason, and camera_pitch is used.
"""
import math
from dataclasses import dataclass

import numpy as np

G = 9.80665
G_TOLERANCE = 0.15      # |mean| within 15 % of g: held still enough to read gravity
MAX_SPREAD_DEG = 10.0   # the samples' directions within this of their mean (rms)
MIN_SAMPLES = 10


class GravityError(ValueError):
    """The accelerometer's samples do not give gravity; the message says why."""


@dataclass
class Gravity:
    pitch_deg: float        # + = looking down (REP-103 pitch of camera_link, nose down)
    roll_deg: float         # about the optical axis (REP-103 roll of camera_link)
    samples: int
    magnitude: float        # m/s^2 of the mean specific force
    spread_deg: float       # rms angle of the samples from their mean direction

    def describe(self):
        return "pitch %.1f deg (+ down), roll %.1f deg from %d accelerometer samples (|a| %.2f m/s^2, spread " \
               "%.1f deg)" % (self.pitch_deg, self.roll_deg, self.samples, self.magnitude, self.spread_deg)


def gravity_from_accel(samples):
    """Gravity of (N, 3) specific forces in an optical frame (m/s^2); GravityError when unusable."""
    a = np.asarray(samples, dtype=float).reshape(-1, 3)
    a = a[np.all(np.isfinite(a), axis=1)]
    if len(a) < MIN_SAMPLES:
        raise GravityError("%d finite accelerometer samples, fewer than %d" % (len(a), MIN_SAMPLES))
    mean = a.mean(axis=0)
    magnitude = float(np.linalg.norm(mean))
    if abs(magnitude - G) > G_TOLERANCE * G:
        raise GravityError("the accelerometer's mean reads %.2f m/s^2, not gravity (%.2f): the camera moved, or "
                           "the stream is not in m/s^2" % (magnitude, G))
    up = mean / magnitude
    norms = np.linalg.norm(a, axis=1)
    cosines = np.clip((a @ up) / np.where(norms > 0, norms, 1.0), -1.0, 1.0)
    spread = float(np.degrees(np.sqrt(np.mean(np.arccos(cosines) ** 2))))
    if spread > MAX_SPREAD_DEG:
        raise GravityError("the accelerometer's samples scatter by %.1f deg (rms), more than %.0f: the camera "
                           "moved" % (spread, MAX_SPREAD_DEG))
    # Up in camera_link axes (x forward = optical z, y left = -optical x, z up = -optical y);
    # camera_link = Ry(pitch) Rx(roll) in the map, so up_link = (-sin p, sin r cos p, cos r cos p).
    ux, uy, uz = float(up[2]), float(-up[0]), float(-up[1])
    pitch = math.degrees(math.asin(max(-1.0, min(1.0, -ux))))
    roll = math.degrees(math.atan2(uy, uz))
    return Gravity(pitch, roll, int(len(a)), magnitude, spread)
