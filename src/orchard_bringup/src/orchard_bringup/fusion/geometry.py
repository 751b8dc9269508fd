"""Map points into an image: the box a tree of known height and crown width would give.

Transforms are orchard_plumbing.transforms' 4x4 arrays (``T_camera_map`` maps map points into
the camera's optical frame); image coordinates are pixel-edge, as the YOLO boxes and the
simulator's truth boxes are (orchard_msgs/TreeDetection, orchard_plumbing.camera).
"""
import math

import numpy as np
from orchard_plumbing.camera import EDGE_OFFSET
from orchard_plumbing.transforms import invert


def project(T_camera_map, points_map, cam):
    """(N, 2) pixel-edge image coordinates of map points in PinholeCamera ``cam`` and (N,)
    in-front flags (a point less than 1 mm in front has coordinates but is flagged)."""
    P = np.asarray(points_map, dtype=np.float64).reshape(-1, 3)
    T = np.asarray(T_camera_map, dtype=np.float64)
    q = P @ T[:3, :3].T + T[:3, 3]
    front = q[:, 2] > 1e-3
    q[~front, 2] = 1.0
    uv, _ = cam.project(q)
    return uv + EDGE_OFFSET, front


def cluster_box(T_camera_map, stem_map, height, width, intr, up=(0.0, 0.0, 1.0)):
    """Image box (x_min, y_min, x_max, y_max) of a tree standing at ``stem_map`` (ground level)
    with ``height`` and crown ``width`` (m), seen from a camera; None when it is behind the camera
    or a value is unknown. ``intr``: the colour camera (PinholeCamera)."""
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
    uv, front = project(T_camera_map, corners, intr)
    if not front.all():
        return None
    return (float(uv[:, 0].min()), float(uv[:, 1].min()), float(uv[:, 0].max()), float(uv[:, 1].max()))
