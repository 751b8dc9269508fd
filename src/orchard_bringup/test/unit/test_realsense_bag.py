"""frames_to_bag / bag_to_frames: a frames folder into a realsense-ros aligned-depth bag and back,
the same pixels; playback's plan for that bag; bad folders, intrinsics and bags refused by name."""
import os
import subprocess
import sys

import cv2
import numpy as np
import pytest

from orchard_bringup.playback.bag_inspection import inspect_bag
from orchard_bringup.playback.layout import PlanOptions, make_plan
from orchard_bringup.realsense_bag import FramesError, bag_to_frames, frames_to_bag, read_intrinsics

NODES = os.path.join(os.path.dirname(__file__), "..", "..", "nodes")
W, H = 32, 24
INFO = """width: 32
height: 24
distortion_model: plumb_bob
D: [0.12, -0.25, 0.001, 0.0005, 0.09]
K: [30.0, 0.0, 15.5, 0.0, 30.0, 11.5, 0.0, 0.0, 1.0]
"""


def _folder(tmp_path, n=3, depth="png"):
    root = tmp_path / "frames"
    (root / "color").mkdir(parents=True)
    (root / "depth").mkdir()
    rng = np.random.default_rng(1)
    frames = []
    for k in range(n):
        rgb = rng.integers(0, 255, (H, W, 3), dtype=np.uint8)
        mm = rng.integers(0, 4000, (H, W)).astype(np.uint16)
        mm[0, :5] = 0                                      # holes
        cv2.imwrite(str(root / "color" / ("f%02d.png" % k)), rgb[:, :, ::-1])
        if depth == "png":
            cv2.imwrite(str(root / "depth" / ("f%02d.png" % k)), mm)
        else:
            np.save(str(root / "depth" / ("f%02d.npy" % k)), mm.astype(np.float32) / 1000.0)
        frames.append((rgb, mm))
    (tmp_path / "info.yaml").write_text(INFO)
    return str(root), str(tmp_path / "info.yaml"), frames


@pytest.mark.parametrize("depth", ["png", "npy"])
def test_a_folder_goes_to_a_bag_and_back_with_the_same_pixels(tmp_path, depth):
    folder, info, frames = _folder(tmp_path, depth=depth)
    bag = str(tmp_path / "rs.bag")
    assert frames_to_bag(folder, info, bag, fps=10.0, start=5.0) == 3
    written, skipped = bag_to_frames(bag, str(tmp_path / "back"))
    assert (written, skipped) == (3, 0)
    for k, (rgb, mm) in enumerate(frames):
        name = "%06d.png" % k
        assert np.array_equal(cv2.imread(str(tmp_path / "back" / "color" / name))[:, :, ::-1], rgb)
        assert np.array_equal(cv2.imread(str(tmp_path / "back" / "depth" / name), cv2.IMREAD_UNCHANGED), mm)
    back = read_intrinsics(str(tmp_path / "back" / "intrinsics.yaml"))
    assert list(back.D) == [0.12, -0.25, 0.001, 0.0005, 0.09] and back.K[0] == 30.0
    stamps = (tmp_path / "back" / "frames.csv").read_text().splitlines()
    assert stamps[0] == "index,name,stamp" and stamps[2].endswith("5.100000000")


def test_playback_plans_pcp_on_the_aligned_depth_of_such_a_bag(tmp_path):
    folder, info, _ = _folder(tmp_path)
    bag = str(tmp_path / "rs.bag")
    frames_to_bag(folder, info, bag)
    plan = make_plan(inspect_bag(bag), PlanOptions())
    assert plan.layout == "realsense" and plan.pcp_input == "aligned" and plan.fixed_camera


def test_camera_calibration_layout_is_read_too(tmp_path):
    path = tmp_path / "calib.yaml"
    path.write_text("image_width: 32\nimage_height: 24\ncamera_name: d435i\ndistortion_model: plumb_bob\n"
                    "camera_matrix: {rows: 3, cols: 3, data: [30, 0, 15.5, 0, 30, 11.5, 0, 0, 1]}\n"
                    "distortion_coefficients: {rows: 1, cols: 5, data: [0.1, 0, 0, 0, 0]}\n")
    info = read_intrinsics(str(path))
    assert (info.width, info.height, info.K[2], info.D[0]) == (32, 24, 15.5, 0.1)


@pytest.mark.parametrize("text, why", [
    ("width: 32\nK: [30, 0, 15.5, 0, 30, 11.5, 0, 0, 1]\n", "width and height"),
    ("width: 32\nheight: 24\nK: [30, 0, 15.5]\n", "K must be 9 finite numbers"),
    ("width: 32\nheight: 24\nK: [0, 0, 15.5, 0, 30, 11.5, 0, 0, 1]\n", "no positive focal length"),
    ("- 1\n", "not a mapping"),
])
def test_bad_intrinsics_are_refused_naming_the_file(tmp_path, text, why):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(FramesError) as err:
        read_intrinsics(str(path))
    assert str(path) in str(err.value) and why in str(err.value)


def test_bad_folders_are_refused_and_no_bag_is_left(tmp_path):
    folder, info, _ = _folder(tmp_path)
    bag = str(tmp_path / "rs.bag")
    os.unlink(os.path.join(folder, "depth", "f01.png"))
    with pytest.raises(FramesError, match="frames without their pair in color/ and depth/: f01"):
        frames_to_bag(folder, info, bag)
    cv2.imwrite(os.path.join(folder, "depth", "f01.png"), np.zeros((H, W), np.uint8))   # 8-bit depth
    with pytest.raises(FramesError, match="f01.png: a depth PNG must be 16-bit single channel"):
        frames_to_bag(folder, info, bag)
    cv2.imwrite(os.path.join(folder, "depth", "f01.png"), np.zeros((H + 1, W), np.uint16))
    with pytest.raises(FramesError, match="frame f01: depth is 32x25, the intrinsics say 32x24"):
        frames_to_bag(folder, info, bag)
    assert not os.path.exists(bag) and not [n for n in os.listdir(str(tmp_path)) if n.startswith(".tmp")]


def test_a_bag_without_the_topics_is_refused_naming_them(tmp_path):
    folder, info, _ = _folder(tmp_path)
    bag = str(tmp_path / "rs.bag")
    frames_to_bag(folder, info, bag)
    with pytest.raises(FramesError, match="has no /camera/depth/image_rect_raw"):
        bag_to_frames(bag, str(tmp_path / "x"), depth_topic="/camera/depth/image_rect_raw")
    (tmp_path / "empty.bag").write_bytes(b"")
    with pytest.raises(FramesError, match="empty"):
        bag_to_frames(str(tmp_path / "empty.bag"), str(tmp_path / "y"))


def test_the_commands_help_and_exit_2_on_bad_input(tmp_path):
    for name in ("frames_to_bag", "bag_to_frames"):
        out = subprocess.run([sys.executable, os.path.join(NODES, name), "--help"], capture_output=True, text=True)
        assert out.returncode == 0 and "usage: %s" % name in out.stdout
    bad = subprocess.run([sys.executable, os.path.join(NODES, "frames_to_bag"), str(tmp_path), "--intrinsics",
                          str(tmp_path / "none.yaml"), "--out", str(tmp_path / "x.bag")], capture_output=True, text=True)
    assert bad.returncode == 2 and "frames_to_bag: error: " in bad.stderr and "Traceback" not in bad.stderr
