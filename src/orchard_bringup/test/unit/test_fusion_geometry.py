import math

import numpy as np
import pytest

from fusion_scene import INTR, T_map_camera
from orchard_bringup.fusion.geometry import cluster_box, invert, matrix_from_quaternion, project, to_map


def test_quaternion_yaw_90_rotates_x_to_y():
    T = matrix_from_quaternion((1, 2, 3), (0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)))
    assert np.allclose(T[:3, :3] @ [1, 0, 0], [0, 1, 0])
    assert np.allclose(T[:3, 3], [1, 2, 3])


def test_quaternion_is_normalised_and_bad_ones_refused():
    T = matrix_from_quaternion((0, 0, 0), (0, 0, 0, 2.0))
    assert np.allclose(T, np.eye(4))
    with pytest.raises(ValueError, match="quaternion"):
        matrix_from_quaternion((0, 0, 0), (0, 0, 0, 0))
    with pytest.raises(ValueError, match="translation"):
        matrix_from_quaternion((float("nan"), 0, 0), (0, 0, 0, 1))


def test_invert_and_to_map_round_trip():
    T = T_map_camera(1.0)
    p = np.array([0.3, -0.2, 2.0])
    q = to_map(T, p)
    assert np.allclose(q, [1.3, -0.5, 1.4])      # optical z = map +y, optical y = map -z
    assert np.allclose(to_map(invert(T), q), p)
    assert np.all(np.isnan(to_map(None, p)))
    assert np.all(np.isnan(to_map(T, (np.nan, 0, 0))))


def test_project_and_cluster_box_of_a_tree_in_front():
    T_cam_map = invert(T_map_camera(0.0))
    uv, front = project(T_cam_map, [[0.0, 0.0, 1.2]], INTR["fx"], INTR["fy"], INTR["cx"], INTR["cy"])
    assert front[0] and np.allclose(uv[0], [320.0, 240.0])
    b = cluster_box(T_cam_map, (0.0, 0.0, 0.0), 2.0, 1.0, (600.0, 600.0, 319.5, 239.5))
    # 2.5 m away: the stem 1.2 m below the axis, the top 0.8 m above, crown +-0.5 m
    assert np.allclose(b, (320 - 120, 240 - 0.8 * 240, 320 + 120, 240 + 1.2 * 240))


def test_cluster_box_behind_or_unknown_is_none():
    T_cam_map = invert(T_map_camera(0.0))
    assert cluster_box(T_cam_map, (0.0, -5.0, 0.0), 2.0, 1.0, (600, 600, 320, 240)) is None
    assert cluster_box(T_cam_map, (0.0, 0.0, 0.0), float("nan"), 1.0, (600, 600, 320, 240)) is None
