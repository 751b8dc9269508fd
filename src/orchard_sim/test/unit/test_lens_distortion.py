"""The colour lens's distortion: raw images whose camera_info D undoes it, boxes in raw pixels."""
import numpy as np
import pytest

from orchard_plumbing.camera import PinholeCamera
from orchard_plumbing.rectify import Rectifier
from orchard_sim.lens_distortion import LensDistortion

INTR = PinholeCamera.from_fov(320, 240, 54.5, 42.0)
D435I_LIKE = [0.14, -0.45, 0.001, -0.002, 0.40]


def test_rectifying_the_raw_depth_gives_back_the_pinhole_one():
    lens = LensDistortion(INTR, D435I_LIKE)
    u, v = np.meshgrid(np.arange(INTR.width), np.arange(INTR.height))
    ideal = (1.0 + 0.001 * u + 0.01 * v).astype(np.float32)     # a depth ramp: every pixel its own value
    raw = lens.depth(ideal)
    assert not np.array_equal(raw, ideal)                         # the lens moved pixels
    back = Rectifier(INTR.camera_info("c", D=D435I_LIKE)).depth(np.where(np.isfinite(raw), raw, 0))
    inner = (slice(20, -20), slice(20, -20))
    # Nearest pixel twice: within one pixel of the ramp (0.01 m per row, 0.001 per column).
    assert np.max(np.abs(back[inner] - ideal[inner])) <= 0.0111


def test_a_pinhole_lens_is_none_and_bad_coefficients_are_named():
    assert LensDistortion.for_coeffs(INTR, [0.0] * 5) is None
    with pytest.raises(ValueError, match="5 finite"):
        LensDistortion(INTR, [0.1, 0.0])
    with pytest.raises(ValueError, match="5 finite"):
        LensDistortion(INTR, [0.1, float("nan"), 0.0, 0.0, 0.0])


def test_pixels_follow_the_remap():
    lens = LensDistortion(INTR, D435I_LIKE)
    rows, cols = np.array([5, 120, 230]), np.array([7, 160, 310])
    # The raw pixel (col, row) sees the pinhole pixel (map_x, map_y): pixels() must send it back.
    x, y = lens.pixels(lens.map_x[rows, cols] + 0.5, lens.map_y[rows, cols] + 0.5)
    assert np.allclose(x, cols + 0.5, atol=1e-3) and np.allclose(y, rows + 0.5, atol=1e-3)
