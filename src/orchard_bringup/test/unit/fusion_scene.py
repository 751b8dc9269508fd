"""A synthetic scene shared by the fusion unit tests: a horizontal camera 2.5 m in front of a row
of trees along the map x axis, looking at +y (the paper's data-collection view, sec. 5)."""
import numpy as np

from orchard_bringup.fusion.geometry import cluster_box
from orchard_plumbing.camera import PinholeCamera
from orchard_plumbing.transforms import invert
from orchard_bringup.fusion.records import Detection, DetectionFrame, TruthBox, TruthFrame, TruthTree

INTR = PinholeCamera(640, 480, 600.0, 600.0, 319.5, 239.5)
R_MAP_OPTICAL = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
TREES = [TruthTree(id=i, x=1.5 * i, y=0.0, row=0, height=h, trunk_diameter=0.06, crown_width=1.0)
         for i, h in enumerate((1.8, 2.1, 1.6))]


def T_map_camera(x, distance=2.5, z=1.2):
    T = np.eye(4)
    T[:3, :3] = R_MAP_OPTICAL
    T[:3, 3] = (x, -distance, z)
    return T


def in_camera(T_map_cam, p_map):
    Ti = invert(T_map_cam)
    return tuple(Ti[:3, :3] @ np.asarray(p_map, float) + Ti[:3, 3])


def true_box(T_map_cam, tree):
    return cluster_box(invert(T_map_cam), (tree.x, tree.y, 0.0), tree.height, tree.crown_width,
                       INTR)


def pcp_frame(stamp, T, trees, dh=0.0, extra=()):
    dets = [Detection("pcp", 1.0, in_camera(T, (t.x, t.y, 0.0)), t.height + dh, 0.9, 0.06, 2.5, point_count=900)
            for t in trees]
    dets += list(extra)
    return DetectionFrame(stamp, "camera_depth_optical_frame", dets, 0.04, T)


def yolo_frame(stamp, T, trees, dh=0.0, method="yolov3-tiny"):
    dets = []
    for t in trees:
        b = true_box(T, t)
        dets.append(Detection(method, 0.8, in_camera(T, (t.x, t.y, t.height / 2)), t.height + dh, 1.0,
                              float("nan"), 2.5, box=b))
    return DetectionFrame(stamp, "camera_color_optical_frame", dets, 0.02, T)


def truth_frame(stamp, T, trees, full=True):
    return TruthFrame(stamp, 640, 480, [TruthBox(t.id, true_box(T, t), full, True, 1.0, 2.5, t.height)
                                        for t in trees])
