"""Detections into the ``map`` frame and map points into an image (plain 4x4 transforms).

``T_map_frame`` maps a point of the detection's frame into the map (tf2's lookup_transform(map,
frame, stamp)); image coordinates are pixel-edge (a pixel's centre at +0.5), as the YOLO boxes and
the simulator's truth boxes are (orchard_sim/frame_truth.py).
"""
import math

import numpy as np


def matrix_from_quaternion(translation, quaternion):
    """4x4 of a translation (x, y, z) and a quaternion (x, y, z, w); the quaternion is normalised.
    Raises ValueError on a non-finite or zero quaternion."""
    x, y, z, w = (float(v) for v in quaternion)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(n) or n < 1e-9:
        raise ValueError("quaternion %r is not a rotation" % ((x, y, z, w),))
    x, y, z, w = x / n, y / n, z / n, w / n
    T = np.eye(4)
    T[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    t = [float(v) for v in translation]
    if not all(math.isfinite(v) for v in t):
        raise ValueError("translation %r is not finite" % (t,))
    T[:3, 3] = t
    return T


def invert(T):
    """Inverse of a rigid 4x4 transform."""
    T = np.asarray(T, dtype=np.float64)
    Ti = np.eye(4)
    Ti[:3, :3] = T[:3, :3].T
    Ti[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return Ti


def to_map(T_map_frame, point):
    """(3,) map coordinates of a point of the frame; NaN when the point or the pose is unknown."""
    p = np.asarray(point, dtype=np.float64).reshape(3)
    if T_map_frame is None or not np.all(np.isfinite(p)):
        return np.full(3, np.nan)
    T = np.asarray(T_map_frame, dtype=np.float64)
    return T[:3, :3] @ p + T[:3, 3]


def project(T_camera_map, points_map, fx, fy, cx, cy):
    """(N, 2) pixel-edge image coordinates of map points and (N,) in-front flags."""
    P = np.asarray(points_map, dtype=np.float64).reshape(-1, 3)
    T = np.asarray(T_camera_map, dtype=np.float64)
    q = P @ T[:3, :3].T + T[:3, 3]
    front = q[:, 2] > 1e-3
    z = np.where(front, q[:, 2], 1.0)
    uv = np.stack([fx * q[:, 0] / z + cx + 0.5, fy * q[:, 1] / z + cy + 0.5], axis=1)
    return uv, front


def cluster_box(T_camera_map, stem_map, height, width, intr, up=(0.0, 0.0, 1.0)):
    """Image box (x_min, y_min, x_max, y_max) of a tree standing at ``stem_map`` (ground level)
    with ``height`` and crown ``width`` (m), seen from a camera; None when it is behind the camera
    or a value is unknown. ``intr`` = (fx, fy, cx, cy)."""
    stem = np.asarray(stem_map, dtype=np.float64).reshape(3)
    if not (np.all(np.isfinite(stem)) and math.isfinite(height) and math.isfinite(width)) or height <= 0:
        return None
    up = np.asarray(up, dtype=np.float64)
    T_map_camera = invert(T_camera_map)
    view = stem - T_map_camera[:3, 3]
    lateral = np.cross(up, view)
    n = np.linalg.norm(lateral)
    if n < 1e-9:
        return None
    lateral *= 0.5 * width / n
    top = stem + height * up
    corners = np.array([stem - lateral, stem + lateral, top - lateral, top + lateral])
    uv, front = project(T_camera_map, corners, *intr)
    if not front.all():
        return None
    return (float(uv[:, 0].min()), float(uv[:, 1].min()), float(uv[:, 0].max()), float(uv[:, 1].max()))
