"""CollisionChecker: stems, leaves, vegetation, forest, ground; grid index vs brute force."""
import numpy as np
import pytest

from orchard_sim.collision import CollisionChecker
from orchard_sim.orchard import generate_world
from orchard_sim.world import MATERIAL_LEAF, OWNER_FOREST, OWNER_GROUND, OWNER_VEGETATION, SEGMENT_TWIG
from orchard_sim.world_config import WorldConfig


@pytest.fixture(scope="module")
def world():
    return generate_world(WorldConfig())


@pytest.fixture(scope="module")
def checker(world):
    return CollisionChecker(world)


def test_path_through_a_stem_hits_that_trunk():
    world = generate_world(WorldConfig(vegetation_fraction=0.0))
    checker = CollisionChecker(world)
    for k in (0, 7, 14):
        t = world.trees[k]
        # Across the row at 0.3 m, from one lane to the next: only the stem is that low.
        contact = checker.check_motion([t.x, t.y - 1.5, 0.3], [t.x, t.y + 1.5, 0.3], 0.05)
        assert contact is not None
        assert contact.what == "tree %d trunk" % k and contact.owner == k
        assert 0.0 < contact.distance <= 0.05 / 2 + 1e-9       # found within half a radius of touching
        gap = np.hypot(contact.center[0] - t.x, contact.center[1] - t.y)
        assert 0.05 < gap < 0.05 + t.trunk_diameter / 2 + 0.02
        assert contact.center[1] < t.y and 0.0 < contact.fraction < 0.5


def test_lane_middle_at_1_5_m_is_free(world, checker):
    cfg = world.config
    for lane in range(cfg.rows - 1):
        y = (lane + 0.5) * cfg.row_spacing
        assert checker.check_motion([-3.0, y, 1.5], [cfg.trees_per_row * cfg.tree_spacing + 2.0, y, 1.5], 0.3) is None
    # ...but the same path along a row is not.
    hit = checker.check_motion([-3.0, 4.0, 1.5], [9.0, 4.0, 1.5], 0.3)
    assert hit is not None and hit.owner >= 0 and hit.what.startswith("tree %d " % hit.owner)


def test_ground_contact(world, checker):
    contact = checker.check_sphere([3.0, 2.0, 0.1], 0.3)
    assert contact.what == "ground" and contact.owner == OWNER_GROUND
    assert contact.distance == pytest.approx(0.2)
    assert checker.check_sphere([3.0, 2.0, 0.1], 0.3, ignore_ground=True) is None
    assert checker.check_sphere([3.0, 2.0, 0.31], 0.3) is None
    down = checker.check_motion([-3.0, 2.0, 1.0], [-3.0, 2.0, -0.5], 0.3)
    assert down.what == "ground" and down.center[2] == pytest.approx(0.3, abs=0.15)
    assert checker.check_motion([-3.0, 2.0, 1.0], [-3.0, 2.0, -0.5], 0.3, ignore_ground=True) is None


def test_ground_contact_follows_the_slope():
    world = generate_world(WorldConfig(slope_deg=10.0))
    checker = CollisionChecker(world)
    x = 10.0                                               # ground at x * tan(10 deg) = 1.76 m
    z = world.ground_z(x, -4.0)
    assert z == pytest.approx(10.0 * np.tan(np.radians(10.0)))
    assert checker.check_sphere([x, -4.0, z + 0.2], 0.3).what == "ground"
    assert checker.check_sphere([x, -4.0, z + 0.4], 0.3) is None


def test_ellipsoid_hits(world, checker):
    p = world.primitives
    leaf = np.flatnonzero(p.ell_material == MATERIAL_LEAF)
    top = leaf[np.argmax(p.ell_center[leaf, 2] + p.ell_radii[leaf, 2])]   # a crown-top clump
    owner = int(p.ell_owner[top])
    c, r = p.ell_center[top], p.ell_radii[top]
    assert checker.check_sphere(c + [0, 0, r[2] + 0.05], 0.1).what == "tree %d leaves" % owner
    # Just above the grown ellipsoid: free.
    assert checker.check_sphere(c + [0, 0, r[2] + 0.12], 0.1) is None
    veg = np.flatnonzero(p.ell_owner == OWNER_VEGETATION)
    lane = veg[np.argmax(np.abs(p.ell_center[veg, 1] - 4.0 * np.round(p.ell_center[veg, 1] / 4.0)))]
    hit = checker.check_sphere(p.ell_center[lane], 0.05, ignore_ground=True)
    assert hit.what == "vegetation" and hit.owner == OWNER_VEGETATION and hit.distance > 0
    crown = np.flatnonzero(p.ell_owner == OWNER_FOREST)[0]
    hit = checker.check_sphere(p.ell_center[crown], 0.3)
    assert hit.what == "forest" and hit.owner == OWNER_FOREST


def test_thin_twig_is_not_stepped_over():
    world = generate_world(WorldConfig(season="leafless", vegetation_fraction=0.0))
    checker = CollisionChecker(world)
    p = world.primitives
    twig = np.flatnonzero((p.seg_kind == SEGMENT_TWIG) & (p.seg_owner == 2))[0]
    mid = 0.5 * (p.seg_p0[twig] + p.seg_p1[twig])
    d = p.seg_p1[twig] - p.seg_p0[twig]
    across = np.cross(d, [0.0, 0.0, 1.0])
    across /= np.linalg.norm(across)
    contact = checker.check_motion(mid - 0.5 * across, mid + 0.5 * across, 0.02)
    assert contact is not None and contact.owner == 2


def test_grid_agrees_with_brute_force(world):
    checker = CollisionChecker(world, cell_size=0.7)
    p = world.primitives
    rng = np.random.default_rng(1)
    lo, hi = world.bounds_min + [0, 0, 0.0], np.array([world.bounds_max[0], world.bounds_max[1], 3.5])
    centres = rng.uniform(lo, hi, (1500, 3))
    # Concentrate half the samples around the trees, where the primitives are.
    stems = np.array([[t.x, t.y, 1.0] for t in world.trees])
    centres[:750] = stems[rng.integers(0, len(stems), 750)] + rng.normal(0, [0.5, 0.5, 0.8], (750, 3))
    radius = 0.15
    hits = 0
    for c in centres:
        got = checker.check_sphere(c, radius, ignore_ground=True)
        rel = c - p.seg_p0
        d = p.seg_p1 - p.seg_p0
        t = np.clip(np.sum(rel * d, 1) / np.sum(d * d, 1), 0, 1)
        dist = np.linalg.norm(rel - t[:, None] * d, axis=1)
        seg_hit = dist < p.seg_r0 + t * (p.seg_r1 - p.seg_r0) + radius
        ell_hit = np.sum(((c - p.ell_center) / (p.ell_radii + radius)) ** 2, axis=1) < 1.0
        expected = bool(seg_hit.any() or ell_hit.any())
        assert (got is not None) == expected
        hits += expected
    assert 100 < hits < 1400                     # both outcomes really were exercised


def test_contact_names_the_part_and_its_depth(world, checker):
    t = world.trees[5]
    # A sphere centred on the stem axis at 0.3 m: penetration = stem radius there + sphere radius.
    c = checker.check_sphere([t.x, t.y, t.z_ground + 0.3], 0.01, ignore_ground=True)
    assert c.what == "tree 5 trunk" and c.owner == 5
    assert c.distance == pytest.approx(t.trunk_diameter / 2 + 0.01, abs=1e-9)
    empty = CollisionChecker(generate_world(WorldConfig(forest=False)))
    assert empty.check_sphere([-200.0, 0.0, 5.0], 0.3) is None
