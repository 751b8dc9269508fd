"""Both renderers of the simulated D435i (the Embree ray caster and the compiled rasteriser):
exact depth, depth range, colour, owner mask, shadows."""
import math

import numpy as np
import pytest

from camera_scenes import ground, look_from, merge, wall_x
from orchard_plumbing.camera import pixel_rays
from orchard_sim import camera_model as cm
from orchard_sim import world as W
from orchard_sim.depth_noise import DepthNoiseConfig
from orchard_sim.lighting import Lighting, lighting_for_day
from orchard_sim.raster import make_renderer
from orchard_sim.renderer import OWNER_SKY, Renderer

INTR = cm.PinholeCamera.from_fov(160, 90, 87.0, 58.0)


@pytest.fixture(params=["raycast", "raster"])
def make(request):
    """The renderer class under test, as a factory with Renderer's arguments."""
    return lambda mesh, lighting, **kw: make_renderer(mesh, lighting, backend=request.param, **kw)


def test_wall_at_known_distance_renders_that_depth_exactly(make):
    r = make(wall_x(2.5, -20, 20, -20, 20), Lighting())
    view = r.render(look_from(0, 0, 0), INTR, want_color=False)
    assert view.rgb is None and view.z.dtype == np.float32 and view.z.shape == (90, 160)
    np.testing.assert_allclose(view.z, 2.5, rtol=1e-6)
    assert np.all(view.owner == W.OWNER_FOREST)
    # Off-centre camera, yawed: still the optical-axis depth, not the ray length.
    view = r.render(look_from(0.5, 1.0, 0.3, yaw=0.2), INTR, want_color=False)
    rays = pixel_rays(INTR)
    T = look_from(0.5, 1.0, 0.3, yaw=0.2)
    d = rays @ T[:3, :3].T
    expected = (2.5 - 0.5) / d[:, 0]                     # t along a ray with optical z = 1
    np.testing.assert_allclose(view.z.ravel(), expected, rtol=1e-5)


def test_ground_depth_matches_the_analytic_plane(make):
    r = make(ground(), Lighting())
    T = look_from(0, 0, 1.5, pitch=0.6)
    view = r.render(T, INTR, want_color=False)
    d = pixel_rays(INTR) @ T[:3, :3].T
    t = np.where(d[:, 2] < 0, -1.5 / np.minimum(d[:, 2], -1e-12), np.inf)
    t[np.abs(t * np.linalg.norm(d, axis=1)) > 69] = np.inf          # beyond the 50 m half-size ground
    sure = np.isfinite(t) & (t < 30)
    np.testing.assert_allclose(view.z.ravel()[sure], t[sure], rtol=1e-5)
    assert np.isinf(view.z.ravel()[d[:, 2] >= 0]).all()               # above the horizon: sky
    assert np.all(view.owner.ravel()[d[:, 2] >= 0] == OWNER_SKY)


def test_wall_beyond_3m_gives_no_depth_and_within_gives_exact_depth(make):
    r = make(wall_x(3.2, -20, 20, -20, 20), Lighting())
    z, rgb = r.render_depth(look_from(0, 0, 0), INTR, DepthNoiseConfig.noiseless(), np.random.default_rng(0),
                            0.28, 3.0)
    assert z.dtype == np.float32 and not z.any()
    assert rgb.shape == (90, 160, 3) and rgb.dtype == np.uint8 and rgb.any()
    r = make(wall_x(2.9, -20, 20, -20, 20), Lighting())
    z, rgb = r.render_depth(look_from(0, 0, 0), INTR, DepthNoiseConfig.noiseless(), np.random.default_rng(0),
                            0.28, 3.0, want_rgb=False)
    assert rgb is None
    np.testing.assert_allclose(z, 2.9, rtol=1e-6)          # float32 ray-triangle precision
    z, _ = r.render_depth(look_from(0, 0, 0), INTR, DepthNoiseConfig(), np.random.default_rng(0), 0.28, 3.0)
    assert 0.5 < (z > 0).mean() < 1.0 and z.max() <= 3.0 # noisy: dropouts and > 3 m removed


def test_sky_above_the_horizon_is_brighter_and_bluer_than_the_ground(make):
    r = make(ground(), lighting_for_day(0))
    view = r.render(look_from(0, 0, 1.5), cm.PinholeCamera.from_fov(320, 180, 87.0, 58.0))
    rgb = view.rgb.astype(float)
    sky, grass = rgb[view.owner == OWNER_SKY], rgb[view.owner == W.OWNER_GROUND]
    assert len(sky) > 1000 and len(grass) > 1000
    assert sky.mean() > grass.mean() + 20
    assert (sky[:, 2] - sky[:, 0]).mean() > (grass[:, 2] - grass[:, 0]).mean() + 20
    assert rgb.std() > 10                                 # not a flat image
    assert grass.std(axis=0).mean() > 2                   # textured ground


def test_owner_mask_matches_the_projected_patch(make):
    patch = wall_x(2.0, -0.5, 0.5, -0.3, 0.3, owner=7, material=W.MATERIAL_BARK)
    r = make(merge(patch, wall_x(5.0, -20, 20, -20, 20)), Lighting())
    view = r.render(look_from(0, 0, 0), INTR)
    rays = pixel_rays(INTR).reshape(90, 160, 3)
    # Optical x right = -y map, optical y down = -z map; the patch spans |y| <= 0.5, |z| <= 0.3 at x = 2.
    half_u, half_v = 0.5 / 2.0, 0.3 / 2.0
    inside = (np.abs(rays[..., 0]) < half_u) & (np.abs(rays[..., 1]) < half_v)
    margin = (np.abs(np.abs(rays[..., 0]) - half_u) < 1.0 / INTR.fx) | \
             (np.abs(np.abs(rays[..., 1]) - half_v) < 1.0 / INTR.fy)
    assert inside.sum() > 100
    assert np.array_equal((view.owner == 7)[~margin], inside[~margin])
    assert np.all(view.owner[~inside & ~margin] == W.OWNER_FOREST)
    np.testing.assert_allclose(view.z[inside & ~margin], 2.0, rtol=1e-6)
    assert np.all(view.tri[view.owner == 7] < 2)          # the patch's two triangles come first


def test_cast_reports_misses_as_inf_and_minus_one():
    r = Renderer(wall_x(2.0, -1, 1, -1, 1), Lighting())
    t, tri = r.cast(np.zeros((3, 3)), np.array([[1, 0, 0], [2, 0, 0], [-1, 0, 0]]))
    assert t.dtype == np.float32 and tri.dtype == np.int32
    assert t[0] == pytest.approx(2.0) and t[1] == pytest.approx(1.0) and np.isinf(t[2])
    assert tri[0] >= 0 and tri[2] == -1
    assert r.occluded(np.zeros((2, 3)), np.array([1.0, 0, 0]), t_max=1.5).tolist() == [False, False]
    assert r.occluded(np.zeros((2, 3)), np.array([1.0, 0, 0])).tolist() == [True, True]


def _shadow_scene():
    # Sun from the east at 45 deg; a roof at z = 3 over x in [3, 20] shades the ground at x in [0, 17].
    sun = Lighting(sun_azimuth_deg=90.0, sun_elevation_deg=45.0, intensity=1.2, ambient=0.2)
    roof = ground(half=1.0, z=0.0)
    roof.vertices = np.array([[3, -20, 3], [20, -20, 3], [20, 20, 3], [3, 20, 3]], np.float32)
    return merge(ground(), roof), sun


def _ground_halves(view, T):
    d = pixel_rays(view.intr) @ T[:3, :3].T
    x = T[0, 3] + view.z.ravel() * d[:, 0]
    grey = view.rgb.reshape(-1, 3).astype(float).mean(axis=1)
    return grey[x < -0.1].mean(), grey[x > 0.1].mean()


def test_cast_shadows_darken_the_ground_and_can_be_turned_off(make):
    mesh, sun = _shadow_scene()
    T = look_from(0, 0, 1.0, pitch=math.pi / 2)
    lit, shaded = _ground_halves(make(mesh, sun, shadows=True).render(T, INTR), T)
    assert shaded < 0.75 * lit
    lit, shaded = _ground_halves(make(mesh, sun, shadows=False).render(T, INTR), T)
    assert shaded == pytest.approx(lit, rel=0.1)


def test_colour_is_deterministic_per_seed_and_differs_between_days(make):
    mesh = merge(ground(), wall_x(6.0, -20, 20, 0, 3))
    T = look_from(0, 0, 1.5)
    a = make(mesh, lighting_for_day(0), seed=3).render(T, INTR).rgb
    b = make(mesh, lighting_for_day(0), seed=3).render(T, INTR).rgb
    c = make(mesh, lighting_for_day(5), seed=3).render(T, INTR).rgb
    assert np.array_equal(a, b)
    assert np.abs(a.astype(int) - c.astype(int)).mean() > 5


def test_texture_is_keyed_on_the_world_not_the_pixel(make):
    # Shift the camera by whole pixels' worth of ground: the same ground point keeps its colour.
    r = make(ground(), Lighting(), shadows=False)
    r.shader.sensor_noise_levels = 0
    intr = cm.PinholeCamera.from_fov(100, 100, 60.0, 60.0)
    step = 1.0 / intr.fx                                  # 1 px at 1 m height, looking down
    T0 = look_from(0.3, 0.2, 1.0, pitch=math.pi / 2)
    T1 = look_from(0.3, 0.2 - 10 * step, 1.0, pitch=math.pi / 2)   # 10 px to the right of the image
    a, b = r.render(T0, intr).rgb.astype(int), r.render(T1, intr).rgb.astype(int)
    assert np.abs(a[:, 10:] - b[:, :-10]).max() <= 2
    assert np.abs(a[:, 10:] - a[:, :-10]).mean() > 1     # and it is not uniform


def test_default_world_smoke(make):
    from orchard_sim import mesh as mesh_mod
    from orchard_sim import orchard
    world = orchard.generate_world()
    mesh = mesh_mod.build_mesh(world)
    cfg = cm.CameraConfig()
    r = make(mesh, lighting_for_day(0))
    tree = world.trees[0]
    # Between the first two rows, 2 m from the first tree, looking at it.
    x, y = tree.x, tree.y + 2.0
    T = cm.T_map_optical(x, y, 1.5, -math.pi / 2, 0.1, cfg, stream="depth")
    intr = cm.PinholeCamera.from_fov(424, 240, 87.0, 58.0)
    view = r.render(T, intr)
    assert (view.owner == tree.id).sum() > 500
    assert np.isfinite(view.z).mean() > 0.5
    z, rgb = r.render_depth(T, intr, cfg.noise, np.random.default_rng(0), cfg.depth_min, cfg.depth_max)
    assert 0.2 < (z > 0).mean() < 1.0 and z.max() <= cfg.depth_max
    assert rgb.std() > 10


def test_max_depth_stops_rays_without_changing_the_noisy_depth(make):
    # Near wall in the lower half; beyond 3 m two walls with an edge between them (left / right).
    mesh = merge(wall_x(2.0, -20, 20, -20, 0.0), wall_x(5.0, 0.0, 20, -20, 20), wall_x(8.0, -20, 20, -20, 20))
    r = make(mesh, Lighting())
    T = look_from(0, 0, 0)
    full = r.render(T, INTR, want_color=False)
    near = r.render(T, INTR, want_color=False, max_depth=3.0)
    far = full.z > 3.0
    assert far.mean() > 0.3 and np.isinf(near.z[far]).all() and np.all(near.owner[far] == OWNER_SKY)
    assert np.array_equal(near.z[~far], full.z[~far])
    cfg = DepthNoiseConfig()
    z, _ = r.render_depth(T, INTR, cfg, np.random.default_rng(5), 0.28, 3.0, want_rgb=False)
    from orchard_sim.depth_noise import apply_depth_noise
    expected = apply_depth_noise(full.z, cfg, np.random.default_rng(5), 0.28, 3.0)
    assert np.array_equal(z, expected)
