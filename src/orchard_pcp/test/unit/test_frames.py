"""Evaluation frames from the simulator core: poses between the rows, truth per frame."""
import math

import numpy as np
import pytest

pytest.importorskip("embreex")

from orchard_pcp import frames  # noqa: E402
from orchard_pcp.frames_folder import load_index, load_owner  # noqa: E402


def test_lane_poses_look_across_at_each_row():
    from orchard_sim.orchard import generate_world
    cfg = frames.FramesConfig(rows=2, trees_per_row=3, frames_per_row=4, step=0.5, camera_distance=2.5)
    world = generate_world(cfg.world_config())
    poses = frames.lane_poses(world, cfg)
    assert len(poses) == 8
    for row, x, y, yaw in poses:
        assert abs(y - (row * cfg.row_spacing - 2.5)) < 1e-9     # rows along x (row_angle 0)
        assert abs(yaw - math.pi / 2) < 1e-9                       # looking at +y, across the rows
    xs = [p[1] for p in poses if p[0] == 0]
    assert abs((xs[-1] - xs[0]) - 1.5) < 1e-9 and abs(0.5 * (xs[0] + xs[-1]) - 1.5) < 1e-9


def test_render_one_small_frame(tmp_path):
    cfg = frames.FramesConfig(rows=1, trees_per_row=3, frames_per_row=1, width=640, height=480,
                              height_min=1.6, height_max=1.8)
    records = frames.render_frames(cfg, str(tmp_path))
    assert len(records) == 1
    rec = records[0]
    T = np.array(rec["T_map_optical"])
    assert abs(T[2, 3] - cfg.camera_height) < 1e-6               # optical centre at the set height
    assert abs(T[2, 2]) < 1e-9                                    # horizontal camera
    index = load_index(str(tmp_path))
    assert len(index["world_trees"]) == 3
    owner = load_owner(str(tmp_path), rec)
    assert owner.shape == (480, 640)
    centre = [b for b in rec["trees"] if b["tree_id"] == 1][0]   # the middle tree faces the camera
    assert centre["fully_in_view"] and centre["in_range_fraction"] > 0.9
    from orchard_pcp.pcd_io import read_pcd
    xyz = read_pcd(str(tmp_path / (rec["name"] + ".pcd")))
    assert xyz.shape == (480, 640, 3)
    z = xyz[..., 2][np.isfinite(xyz[..., 2])]
    assert z.min() > 0.2 and z.max() <= 3.0 + 1e-3                # the D435i's 3 m range
