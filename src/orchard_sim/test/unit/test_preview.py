"""preview_world core (orchard_sim.preview): one PNG with the top view, a colour and a depth frame."""
import math
import os
import subprocess
import sys

import cv2
import numpy as np
import pytest

from orchard_sim.orchard import generate_world
from orchard_sim.preview import PreviewCamera, render_preview
from orchard_sim.world_config import WorldConfig

HERE = os.path.dirname(os.path.abspath(__file__))
PKG = os.path.abspath(os.path.join(HERE, "..", ".."))


@pytest.fixture(scope="module")
def preview(tmp_path_factory):
    path = str(tmp_path_factory.mktemp("preview") / "world.png")
    info = render_preview(WorldConfig(), path, resolution=(640, 480))
    return path, info


def test_png_is_written_with_non_trivial_content(preview):
    path, info = preview
    img = cv2.imread(path)
    assert img is not None and img.shape == (1000, 1920, 3)
    assert img.std() > 25.0
    colours = np.unique(img.reshape(-1, 3) // 8, axis=0)
    assert len(colours) > 500
    # The left half holds the top view: tree crown green (#4caf50 blended) is there.
    left = img[:, :900].astype(int)
    b, g, r = left[..., 0], left[..., 1], left[..., 2]
    assert np.count_nonzero((g > r + 30) & (g > b + 30)) > 2000
    # The lower right holds the depth frame: black invalid pixels and colour-mapped valid ones.
    depth_panel = img[560:950, 1100:1800]
    assert np.count_nonzero(depth_panel.max(axis=2) < 10) > 5000
    assert np.count_nonzero(depth_panel.max(axis=2) > 150) > 5000


def test_preview_frame_sees_the_faced_row(preview):
    _, info = preview
    assert info["trees"] == 15
    assert info["boxes"] >= 1 and info["labelled"] >= 1
    assert 0.05 < info["valid_depth_fraction"] < 0.95


def test_default_camera_stands_in_the_lane_facing_row_0():
    world = generate_world(WorldConfig())
    x, y, h, yaw, pitch = PreviewCamera().pose(world)
    assert (x, y, h) == pytest.approx((3.0, 2.0, 1.5))      # middle of row 0, half a row spacing off
    assert yaw == pytest.approx(-math.pi / 2)                # facing -y, towards row 0
    assert pitch == pytest.approx(math.radians(5.0))
    x, y, _, yaw, _ = PreviewCamera(row=1, lane=-1, standoff=1.5).pose(world)
    assert (x, y) == pytest.approx((3.0, 2.5)) and yaw == pytest.approx(math.pi / 2)


def test_command_line(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.path.join(PKG, "src") + os.pathsep + os.environ.get("PYTHONPATH", ""))
    node = os.path.join(PKG, "nodes", "preview_world")
    assert os.access(node, os.X_OK)
    r = subprocess.run([sys.executable, node, "--help"], capture_output=True, text=True, env=env)
    assert r.returncode == 0 and "--trees-per-row" in r.stdout and "--season" in r.stdout
    r = subprocess.run([sys.executable, node, "--out", str(tmp_path / "w.png"), "--height-min", "3",
                        "--height-max", "2"], capture_output=True, text=True, env=env)
    assert r.returncode == 2 and "height_max" in r.stderr
    assert not (tmp_path / "w.png").exists()
    r = subprocess.run([sys.executable, node, "--out", str(tmp_path / "w.png"), "--rows", "2",
                        "--trees-per-row", "3", "--season", "leafless", "--resolution", "640x480"],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert "6 trees" in r.stdout
    assert cv2.imread(str(tmp_path / "w.png")).shape == (1000, 1920, 3)
