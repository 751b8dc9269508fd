"""Rigid transforms as 4x4 NumPy arrays, on tf's own conversions (tf.transformations).

``T_parent_child`` maps child-frame points into the parent frame, as tf2's
lookup_transform(parent, child). Quaternions are (x, y, z, w), as geometry_msgs and tf order them.
A zero or non-finite quaternion is refused everywhere: it is no rotation.
"""
import math

import numpy as np
from tf import transformations as tft


def _checked_quaternion(quaternion):
    q = np.array([float(v) for v in quaternion], dtype=np.float64)
    n = float(np.linalg.norm(q)) if q.shape == (4,) else float("nan")
    if q.shape != (4,) or not math.isfinite(n) or n < 1e-9:
        raise ValueError("quaternion %r is not a rotation" % (tuple(quaternion),))
    return q / n


def transform(R, t):
    """4x4 of a 3x3 rotation and a translation."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def invert(T):
    """Inverse of a rigid 4x4 transform."""
    T = np.asarray(T, dtype=np.float64)
    R = T[:3, :3]
    return transform(R.T, -R.T @ T[:3, 3])


def matrix_from_quaternion(translation, quaternion):
    """4x4 of a translation (x, y, z) and a quaternion (x, y, z, w), normalised first.
    ValueError on a zero or non-finite quaternion or a non-finite translation."""
    T = tft.quaternion_matrix(_checked_quaternion(quaternion))
    t = [float(v) for v in translation]
    if len(t) != 3 or not all(math.isfinite(v) for v in t):
        raise ValueError("translation %r is not finite" % (t,))
    T[:3, 3] = t
    return T


def quaternion_from_matrix(R):
    """(x, y, z, w) of a 3x3 (or 4x4) rotation, w >= 0."""
    M = np.eye(4)
    R = np.asarray(R, dtype=np.float64)
    M[:3, :3] = R[:3, :3]
    q = tft.quaternion_from_matrix(M)
    return tuple(float(v) for v in (-q if q[3] < 0 else q))


def yaw_from_quaternion(quaternion):
    """Heading (rad, counter-clockwise about z) of a quaternion (x, y, z, w)."""
    return float(tft.euler_from_quaternion(_checked_quaternion(quaternion), axes="sxyz")[2])


def quaternion_from_yaw(yaw):
    """(x, y, z, w) of a rotation by ``yaw`` about z."""
    return tuple(float(v) for v in tft.quaternion_about_axis(float(yaw), (0.0, 0.0, 1.0)))


def quaternion_from_rpy(roll, pitch, yaw=0.0):
    """(x, y, z, w) of Rz(yaw) Ry(pitch) Rx(roll) (REP-103 roll, pitch, yaw; rad)."""
    return tuple(float(v) for v in tft.quaternion_from_euler(float(roll), float(pitch), float(yaw), axes="sxyz"))


def to_frame(T_frame_other, point):
    """(3,) coordinates in the frame of a point of the other frame; NaN when the point or the
    transform is unknown (None)."""
    p = np.asarray(point, dtype=np.float64).reshape(3)
    if T_frame_other is None or not np.all(np.isfinite(p)):
        return np.full(3, np.nan)
    T = np.asarray(T_frame_other, dtype=np.float64)
    return T[:3, :3] @ p + T[:3, 3]
