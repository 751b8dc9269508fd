"""The fixed camera pose used when a bag has no tf to the map frame (realsense-ros bags).

map -> camera_link: the camera ``height`` m above the map origin, pitched by ``pitch_deg``
(REP-103: rotation about camera_link's y axis; + = looking down), rolled by ``roll_deg`` (about its
x axis), yaw 0; pitch and roll from the bag's accelerometer where it has one (imu_gravity.py),
else camera_pitch and no roll. Detections then
land in a map frame that moves with the camera: heights above the ground are right, tree
positions are relative to the camera. Optical frames a bag's /tf_static lacks are added with
realsense-ros' zero-offset optical rotation (z forward, x right, y down).
"""
import math

from orchard_plumbing.transforms import quaternion_from_rpy

# camera_link (x forward, y left, z up) -> *_optical_frame (z forward, x right, y down), (x, y, z, w).
OPTICAL_ROTATION = (-0.5, 0.5, -0.5, 0.5)


def fixed_camera_transform(pitch_deg, height, roll_deg=0.0):
    """(translation xyz, quaternion xyzw) of camera_link in the map frame: Ry(pitch) Rx(roll)."""
    if not -90.0 <= pitch_deg <= 90.0:
        raise ValueError("camera_pitch %.1f deg is outside [-90, 90]" % pitch_deg)
    if not 0.0 <= height <= 100.0:
        raise ValueError("camera_height %.2f m is outside [0, 100]" % height)
    return (0.0, 0.0, float(height)), quaternion_from_rpy(math.radians(roll_deg), math.radians(pitch_deg))


def camera_attitude(info, gravity, camera_pitch):
    """(pitch deg, roll deg, how they were found) of the fixed camera: the accelerometer's
    (gravity auto or imu) where the bag has one that reads gravity, else camera_pitch, no roll.
    gravity imu without a usable accelerometer: PlaybackError naming why."""
    from .errors import PlaybackError
    from .imu_gravity import GravityError, gravity_from_accel
    if gravity != "pitch":
        why = "the bag has no accelerometer (.../accel/sample)"
        for topic, samples in sorted(info.accel.items()):
            try:
                g = gravity_from_accel(samples)
                return g.pitch_deg, g.roll_deg, "gravity from %s: %s" % (topic, g.describe())
            except GravityError as exc:
                why = "%s: %s" % (topic, exc)
        if gravity == "imu":
            raise PlaybackError("gravity imu: %s" % why)
        return camera_pitch, 0.0, "camera_pitch %.1f deg, no roll (%s)" % (camera_pitch, why)
    return camera_pitch, 0.0, "camera_pitch %.1f deg, no roll (gravity pitch)" % camera_pitch


def missing_optical_frames(info, camera_frame, frames):
    """Frames of ``frames`` (image / cloud frame ids) that the bag's tf does not link to camera_frame."""
    return sorted({f for f in frames if f and f != camera_frame and not info.connected(camera_frame, f)})


def fixed_transforms(info, plan_frames, pitch_deg, height, map_frame="map", camera_frame="camera_link", roll_deg=0.0):
    """[(parent, child, translation, quaternion)] to publish on /tf_static for a bag without tf."""
    t, q = fixed_camera_transform(pitch_deg, height, roll_deg)
    out = [(map_frame, camera_frame, t, q)]
    for f in missing_optical_frames(info, camera_frame, plan_frames):
        out.append((camera_frame, f, (0.0, 0.0, 0.0), OPTICAL_ROTATION))
    return out
