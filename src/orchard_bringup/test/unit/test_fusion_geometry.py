import numpy as np

from fusion_scene import INTR, T_map_camera
from orchard_bringup.fusion.geometry import cluster_box, project
from orchard_plumbing.camera import PinholeCamera
from orchard_plumbing.transforms import invert


def test_project_and_cluster_box_of_a_tree_in_front():
    T_cam_map = invert(T_map_camera(0.0))
    uv, front = project(T_cam_map, [[0.0, 0.0, 1.2]], INTR)
    assert front[0] and np.allclose(uv[0], [320.0, 240.0])
    b = cluster_box(T_cam_map, (0.0, 0.0, 0.0), 2.0, 1.0, PinholeCamera(640, 480, 600.0, 600.0, 319.5, 239.5))
    # 2.5 m away: the stem 1.2 m below the axis, the top 0.8 m above, crown +-0.5 m
    assert np.allclose(b, (320 - 120, 240 - 0.8 * 240, 320 + 120, 240 + 1.2 * 240))


def test_cluster_box_behind_or_unknown_is_none():
    T_cam_map = invert(T_map_camera(0.0))
    assert cluster_box(T_cam_map, (0.0, -5.0, 0.0), 2.0, 1.0, PinholeCamera(640, 480, 600, 600, 320, 240)) is None
    assert cluster_box(T_cam_map, (0.0, 0.0, 0.0), float("nan"), 1.0, PinholeCamera(640, 480, 600, 600, 320, 240)) is None
