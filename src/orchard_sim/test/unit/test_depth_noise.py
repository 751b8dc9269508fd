"""D435i depth error model, depth image encoding and organized clouds."""
import numpy as np
import pytest

from orchard_sim import camera_model as cm
from orchard_plumbing.params import ConfigError
from orchard_sim.depth_noise import (DepthNoiseConfig, apply_depth_noise, colorize_cloud, depth_to_cloud,
                                     discontinuities, to_depth_image_mm)

H, W = 240, 320


@pytest.mark.parametrize("z0", [1.0, 2.0])
def test_plane_depth_is_unbiased_with_sigma_growing_with_z_squared(z0):
    cfg = DepthNoiseConfig()
    z = apply_depth_noise(np.full((H, W), z0, np.float32), cfg, np.random.default_rng(1), 0.28, 3.0)
    valid = z[z > 0]
    assert z.dtype == np.float32 and z.shape == (H, W)
    assert len(valid) > 0.9 * H * W
    assert abs(valid.mean() - z0) < 0.01
    sigma = cfg.rms_coeff * z0 ** 2
    assert abs(valid.std() - sigma) < 0.3 * sigma


def test_nothing_beyond_depth_max_or_below_depth_min_or_on_a_miss():
    cfg = DepthNoiseConfig()
    rng = np.random.default_rng(2)
    near_max = apply_depth_noise(np.full((H, W), 2.95, np.float32), cfg, rng, 0.28, 3.0)
    assert near_max.max() <= 3.0
    assert (near_max == 0).mean() > 0.1                  # noise pushed some beyond 3 m: dropped
    assert not apply_depth_noise(np.full((H, W), 3.5, np.float32), cfg, rng, 0.28, 3.0).any()
    assert not apply_depth_noise(np.full((H, W), 0.2, np.float32), cfg, rng, 0.28, 3.0).any()
    assert not apply_depth_noise(np.full((H, W), np.inf, np.float32), cfg, rng, 0.28, 3.0).any()


def test_noiseless_config_returns_the_truth_in_range():
    z = np.full((H, W), 1.234, np.float32)
    z[:10] = np.inf
    out = apply_depth_noise(z, DepthNoiseConfig.noiseless(), np.random.default_rng(0), 0.28, 3.0)
    assert np.all(out[10:] == np.float32(1.234)) and np.all(out[:10] == 0)


def test_edges_drop_out_at_discontinuities_only():
    z = np.full((H, W), 1.0, np.float32)
    z[:, W // 2:] = 2.0
    assert discontinuities(z, 0.08)[:, W // 2 - 1: W // 2 + 1].all()
    assert discontinuities(z, 0.08).sum() == 2 * H
    cfg = DepthNoiseConfig(rms_coeff=0.0, dropout_prob=0.0, hole_count=0.0, edge_dropout_prob=0.6)
    out = apply_depth_noise(z, cfg, np.random.default_rng(4), 0.28, 3.0)
    edge = out[:, W // 2 - 1: W // 2 + 1]
    assert 0.5 < (edge == 0).mean() < 0.7
    assert np.all(out[:, : W // 2 - 1] == 1.0) and np.all(out[:, W // 2 + 1:] == 2.0)
    # A tilted plane (a few mm per pixel) is no discontinuity.
    ramp = np.tile(np.linspace(1.0, 2.0, W, dtype=np.float32), (H, 1))
    assert not discontinuities(ramp, 0.08).any()


def test_flying_pixels_lie_between_the_front_and_the_surface_behind():
    z = np.full((H, W), 1.0, np.float32)
    z[:, W // 2:] = 2.0
    z[: H // 4, : W // 4] = np.inf            # sky beside the front: nothing to mix with there
    cfg = DepthNoiseConfig(rms_coeff=0.0, dropout_prob=0.0, hole_count=0.0, edge_dropout_prob=0.0,
                           flying_pixel_prob=0.5)
    out = apply_depth_noise(z, cfg, np.random.default_rng(4), 0.28, 3.0)
    front = out[:, W // 2 - 1]
    flying = (front > 1.0) & (front < 2.0)
    assert 0.4 < flying.mean() < 0.6                   # half of the front's edge pixels fly
    assert np.all((front == 1.0) | flying)
    assert np.all(out[:, W // 2] == 2.0)               # the back edge has nothing farther behind it
    rest = np.ones((H, W), bool)
    rest[:, W // 2 - 1] = False
    assert np.all(out[rest] == np.where(np.isfinite(z), z, 0)[rest])   # nothing else changed, not the sky's edge
    again = apply_depth_noise(z, cfg, np.random.default_rng(4), 0.28, 3.0)
    assert np.array_equal(out, again)
    off = apply_depth_noise(z, DepthNoiseConfig(rms_coeff=0.0, dropout_prob=0.0, hole_count=0.0,
                                                edge_dropout_prob=0.0), np.random.default_rng(4), 0.28, 3.0)
    assert not ((off > 1.0) & (off < 2.0)).any()
    with pytest.raises(ConfigError, match="flying_pixel_prob"):
        DepthNoiseConfig(flying_pixel_prob=1.5)


def test_random_dropouts_and_holes_are_seeded():
    z = np.full((H, W), 1.5, np.float32)
    cfg = DepthNoiseConfig(rms_coeff=0.0, dropout_prob=0.02, hole_count=4.0, hole_radius_px=10.0,
                           edge_dropout_prob=0.0)
    a = apply_depth_noise(z, cfg, np.random.default_rng(7), 0.28, 3.0)
    b = apply_depth_noise(z, cfg, np.random.default_rng(7), 0.28, 3.0)
    c = apply_depth_noise(z, cfg, np.random.default_rng(8), 0.28, 3.0)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    invalid = (a == 0).mean()
    assert 0.02 < invalid < 0.2
    holes_only = apply_depth_noise(z, DepthNoiseConfig(rms_coeff=0.0, dropout_prob=0.0, hole_count=4.0,
                                                       hole_radius_px=10.0, edge_dropout_prob=0.0),
                                   np.random.default_rng(9), 0.28, 3.0)
    assert (holes_only == 0).any()


def test_depth_image_is_uint16_millimetres_with_zero_invalid():
    z = np.array([[1.2344, 0.0, np.nan], [np.inf, 2.0006, 70.0]], np.float32)
    mm = to_depth_image_mm(z)
    assert mm.dtype == np.uint16
    assert mm.tolist() == [[1234, 0, 0], [0, 2001, 65535]]


def test_depth_to_cloud_is_organized_with_nan_where_invalid():
    intr = cm.PinholeCamera.from_fov(W, H, 87.0, 58.0)
    z = np.full((H, W), 2.0, np.float32)
    z[5, 7] = 0.0
    z[6, 8] = np.inf
    cloud = depth_to_cloud(z, intr)
    assert cloud.shape == (H, W, 3) and cloud.dtype == np.float32
    assert np.isnan(cloud[5, 7]).all() and np.isnan(cloud[6, 8]).all()
    assert np.isfinite(cloud).all(axis=2).sum() == H * W - 2
    np.testing.assert_allclose(cloud[10, 20], [(20 - intr.cx) / intr.fx * 2, (10 - intr.cy) / intr.fy * 2, 2.0],
                               rtol=1e-6)
    np.testing.assert_allclose(depth_to_cloud(to_depth_image_mm(z), intr)[10, 20], cloud[10, 20], rtol=1e-6)
    with pytest.raises(ValueError):
        depth_to_cloud(z[:10], intr)


def test_colorize_cloud_looks_up_the_colour_image():
    intr = cm.PinholeCamera.from_fov(W, H, 87.0, 58.0)
    cloud = depth_to_cloud(np.full((H, W), 1.0, np.float32), intr)
    cloud[0, 0] = np.nan
    rgb = np.random.default_rng(0).integers(0, 256, (H, W, 3)).astype(np.uint8)
    out = colorize_cloud(cloud, np.eye(4), intr, rgb)
    assert np.array_equal(out[1:], rgb[1:]) and not out[0, 0].any()
    shifted = np.eye(4)
    shifted[0, 3] = 1.0 / intr.fx                        # 1 px to the right at 1 m
    out = colorize_cloud(cloud, shifted, intr, rgb)
    assert np.array_equal(out[5, 10], rgb[5, 11])


def test_noise_config_validation_names_the_field():
    with pytest.raises(ConfigError) as err:
        DepthNoiseConfig(dropout_prob=1.5)
    assert err.value.param == "camera/noise/dropout_prob"
    with pytest.raises(ConfigError) as err:
        DepthNoiseConfig.from_dict({"holes": 3})
    assert err.value.param == "camera/noise/holes"
    assert DepthNoiseConfig(seed=5).make_rng(9).integers(1000) == np.random.default_rng(5).integers(1000)
    assert DepthNoiseConfig().make_rng(9).integers(1000) == np.random.default_rng(9).integers(1000)


def test_compiled_coloured_cloud_equals_the_numpy_one_packed_too():
    from orchard_sim import native
    from orchard_sim.depth_noise import coloured_cloud, pack_cloud
    if not native.available():
        pytest.fail("liborchard_render.so does not load: build the workspace (make build)")
    depth_intr = cm.PinholeCamera.from_fov(W, H, 87.0, 58.0)
    color_intr = cm.PinholeCamera.from_fov(200, 150, 69.0, 42.0)
    rng = np.random.default_rng(3)
    z = rng.uniform(0.3, 3.0, (H, W)).astype(np.float32)
    z[rng.random((H, W)) < 0.1] = 0.0                       # holes
    rgb = rng.integers(0, 256, (150, 200, 3)).astype(np.uint8)
    T = np.eye(4)
    T[0, 3] = -0.015                                          # the D435i's colour-depth baseline
    cloud, cloud_rgb, points = coloured_cloud(z, depth_intr, T, color_intr, rgb, packed=True)
    ref = depth_to_cloud(z, depth_intr)
    ref_rgb = colorize_cloud(ref, T, color_intr, rgb)
    np.testing.assert_allclose(cloud, ref, rtol=1e-6, atol=1e-7, equal_nan=True)
    assert np.array_equal(cloud_rgb, ref_rgb)
    assert np.array_equal(points.view(np.uint32), pack_cloud(cloud, cloud_rgb).view(np.uint32))
