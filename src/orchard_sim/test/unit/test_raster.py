"""The compiled rasteriser gives the ray caster's frames on the default world."""
import math

import numpy as np
import pytest

from orchard_plumbing.transforms import invert
from orchard_sim import camera_model as cm
from orchard_sim import frame_truth, mesh, native, orchard
from orchard_sim.depth_noise import _noise_numpy, _noise_native, coloured_cloud, colorize_cloud, depth_to_cloud
from orchard_sim.lighting import lighting_for_day
from orchard_sim.raster import RasterRenderer, make_renderer
from orchard_sim.renderer import Renderer


@pytest.fixture(scope="module")
def scene():
    world = orchard.generate_world()
    m = mesh.build_mesh(world)
    light = lighting_for_day(0)
    return world, m, RasterRenderer(m, light), Renderer(m, light)


POSES = [  # (tree index, dx, dy, z, yaw, gimbal pitch): a collection view, a lane, across rows, top-down
    (7, 0.0, 2.0, 1.5, -math.pi / 2, 0.1), (7, 0.7, -2.0, 2.5, math.pi / 2, 0.4), (2, -3.0, 1.9, 3.5, 0.3, 0.0),
    (7, 0.0, 0.0, 5.5, 0.0, 1.5)]


@pytest.mark.parametrize("pose", POSES)
def test_depth_owner_colour_and_truth_boxes_match_the_ray_caster(scene, pose):
    world, m, raster, raycast = scene
    t = world.trees[pose[0]]
    cfg = cm.CameraConfig()
    T = cm.T_map_optical(t.x + pose[1], t.y + pose[2], pose[3], pose[4], pose[5], cfg, stream="color")
    intr = cm.PinholeCamera.from_fov(640, 360, 69.0, 42.0)
    a = raster.render(T, intr, rng=np.random.default_rng(0))
    b = raycast.render(T, intr, rng=np.random.default_rng(0))
    assert (a.owner == b.owner).mean() > 0.9995
    assert np.array_equal(np.isinf(a.z), np.isinf(b.z))
    hit = np.isfinite(b.z)
    rel = np.abs(a.z[hit] - b.z[hit]) / b.z[hit]
    # float32 either way; a silhouette pixel may meet the neighbouring triangle instead
    assert (rel < 1e-5).mean() > 0.9999 and (rel > 1e-3).mean() < 1e-4
    # Colour: the same shading up to the sensor noise (two independent uniform draws in [-3, 3]
    # differ by 2.3 levels on average) and shadow edges (a texel of the sun's depth map).
    diff = np.abs(a.rgb.astype(int) - b.rgb.astype(int))
    assert diff.mean() < 5.0
    assert (diff.max(axis=2) > 20).mean() < 0.05
    np.testing.assert_allclose(a.rgb.reshape(-1, 3).mean(axis=0), b.rgb.reshape(-1, 3).mean(axis=0), atol=1.0)
    boxes_a = frame_truth.tree_boxes(world, m, T, intr, a, 3.0)
    boxes_b = frame_truth.tree_boxes(world, m, T, intr, b, 3.0)
    assert [x.tree_id for x in boxes_a] == [x.tree_id for x in boxes_b]
    for x, y in zip(boxes_a, boxes_b):
        assert (x.x_min, x.y_min, x.x_max, x.y_max, x.fully_in_view) == (y.x_min, y.y_min, y.x_max, y.y_max,
                                                                         y.fully_in_view)
        assert abs(x.pixel_count - y.pixel_count) <= max(3, 0.002 * y.pixel_count)
        assert x.visible_fraction == pytest.approx(y.visible_fraction, abs=0.01)


def test_depth_noise_and_cloud_give_the_same_bits_compiled_and_in_numpy(scene):
    world, _, raster, _ = scene
    cfg = cm.CameraConfig()
    t = world.trees[7]
    Td = cm.T_map_optical(t.x, t.y + 2.0, 1.5, -math.pi / 2, 0.1, cfg, stream="depth")
    Tc = cm.T_map_optical(t.x, t.y + 2.0, 1.5, -math.pi / 2, 0.1, cfg, stream="color")
    di, ci = cm.PinholeCamera.from_fov(424, 240, 87.0, 58.0), cm.PinholeCamera.from_fov(320, 240, 54.5, 42.0)
    z = raster.render(Td, di, want_color=False).z
    compiled = _noise_native(native.library(), z, cfg.noise, 99, cfg.depth_min, cfg.depth_max)
    assert np.array_equal(compiled, _noise_numpy(z, cfg.noise, 99, cfg.depth_min, cfg.depth_max))
    assert 0.2 < (compiled > 0).mean() < 0.9
    rgb = raster.render(Tc, ci).rgb
    cloud, cloud_rgb = coloured_cloud(compiled, di, invert(Tc) @ Td, ci, rgb)
    ref = depth_to_cloud(compiled, di)
    np.testing.assert_allclose(cloud, ref, rtol=1e-6, equal_nan=True)
    assert np.array_equal(cloud_rgb, colorize_cloud(ref, invert(Tc) @ Td, ci, rgb))


def test_auto_falls_back_to_the_ray_caster_and_says_why(monkeypatch, scene):
    _, m, _, _ = scene
    from orchard_sim import raster

    def missing():
        raise native.NativeUnavailable("liborchard_render.so not found")

    monkeypatch.setattr(raster, "library", missing)
    said = []
    r = make_renderer(m, lighting_for_day(0), backend="auto", log=said.append)
    assert isinstance(r, Renderer) and "ray casting" in said[0] and "not found" in said[0]
    with pytest.raises(native.NativeUnavailable):
        make_renderer(m, lighting_for_day(0), backend="raster")
    with pytest.raises(ValueError, match="renderer backend"):
        make_renderer(m, lighting_for_day(0), backend="opengl")
