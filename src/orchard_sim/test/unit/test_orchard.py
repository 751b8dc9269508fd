"""generate_world: layout, per-tree truth measured on the geometry, determinism, surroundings."""
import math
import time

import numpy as np
import pytest

from orchard_sim.mesh import build_mesh
from orchard_sim.orchard import generate_world, orchard_rectangle_uv, row_frame
from orchard_sim.world import (MATERIAL_FOREST_BARK, MATERIAL_FOREST_LEAF, MATERIAL_LEAF, OWNER_FOREST,
                               OWNER_VEGETATION, SEGMENT_BRANCH, SEGMENT_TRUNK, SEGMENT_TWIG)
from orchard_sim.world_config import WorldConfig


@pytest.fixture(scope="module")
def world():
    return generate_world(WorldConfig())


def top_of(prims, owner):
    s, e = prims.seg_owner == owner, prims.ell_owner == owner
    tops = [prims.seg_p0[s, 2] + prims.seg_r0[s], prims.seg_p1[s, 2] + prims.seg_r1[s],
            prims.ell_center[e, 2] + prims.ell_radii[e, 2]]
    return np.max(np.concatenate(tops))


def test_default_world_has_15_trees_with_contiguous_ids(world):
    assert len(world.trees) == 15
    assert [t.id for t in world.trees] == list(range(15))
    assert [(t.row, t.index_in_row) for t in world.trees] == [(r, j) for r in range(3) for j in range(5)]
    owners = set(np.unique(world.primitives.seg_owner[world.primitives.seg_owner >= 0]).tolist())
    assert owners == set(range(15))


def test_trees_stand_on_the_planting_grid(world):
    for t in world.trees:
        assert abs(t.x - 1.5 * t.index_in_row) < 0.25
        assert abs(t.y - 4.0 * t.row) < 0.25


def test_heights_in_range_and_equal_to_the_geometry_top(world):
    heights = [t.height for t in world.trees]
    assert min(heights) >= 1.5 and max(heights) <= 3.0
    assert max(heights) - min(heights) > 0.3          # really sampled, not one constant
    for t in world.trees:
        assert t.height == pytest.approx(top_of(world.primitives, t.id) - t.z_ground, abs=1e-9)
        assert t.bbox_max[2] - t.z_ground == pytest.approx(t.height, abs=1e-9)


def test_trunk_diameter_in_range_and_measured_at_30_cm(world):
    p = world.primitives
    for t in world.trees:
        assert 0.04 <= t.trunk_diameter <= 0.08
        s = np.flatnonzero((p.seg_owner == t.id) & (p.seg_kind == SEGMENT_TRUNK))[0]
        z0, z1 = p.seg_p0[s, 2] - t.z_ground, p.seg_p1[s, 2] - t.z_ground
        assert z0 < 0.0 < 0.3 < z1                    # the stem starts in the ground and spans 0.3 m
        f = (0.3 - z0) / (z1 - z0)
        assert t.trunk_diameter == pytest.approx(2 * (p.seg_r0[s] + f * (p.seg_r1[s] - p.seg_r0[s])))
        assert p.seg_r0[s] > p.seg_r1[s]               # it tapers


def test_tree_anatomy(world):
    p = world.primitives
    cfg = world.config
    for t in world.trees:
        own = p.seg_owner == t.id
        branches = np.flatnonzero(own & (p.seg_kind == SEGMENT_BRANCH))
        # Scaffolds are two segments each; their count and start heights follow the config.
        assert cfg.branch_count_min <= len(branches) // 2 <= cfg.branch_count_max
        starts = p.seg_p0[branches[: len(branches) // 2], 2] - t.z_ground
        assert starts.min() >= 0.45 and starts.min() <= 1.0
        assert (own & (p.seg_kind == SEGMENT_TWIG)).sum() >= 2 * len(branches) // 2
        assert ((p.ell_owner == t.id) & (p.ell_material == MATERIAL_LEAF)).sum() > 5


def test_crown_width_is_the_widest_reach_from_the_stem(world):
    for t in world.trees:
        half = 0.5 * t.crown_width
        extent = np.max(np.abs(np.concatenate([t.bbox_min[:2], t.bbox_max[:2]]) - np.tile([t.x, t.y], 2)))
        # The box touches the farthest point along x or y; a diagonal point can reach farther.
        assert extent <= half + 1e-9
        assert half <= math.hypot(max(t.bbox_max[0] - t.x, t.x - t.bbox_min[0]),
                                  max(t.bbox_max[1] - t.y, t.y - t.bbox_min[1])) + 1e-9
        assert 0.5 < t.crown_width < 3.0


def test_missing_trees_are_removed_and_the_rest_unchanged():
    full = generate_world(WorldConfig())
    holes = generate_world(WorldConfig(missing=4))
    assert len(holes.trees) == 11
    assert [t.id for t in holes.trees] == list(range(11))
    slots = [(t.row, t.index_in_row) for t in holes.trees]
    assert len(set(slots)) == 11 and slots == sorted(slots)
    by_slot = {(t.row, t.index_in_row): t for t in full.trees}
    for t in holes.trees:                              # a tree's shape depends on its slot only
        ref = by_slot[(t.row, t.index_in_row)]
        assert (t.x, t.y, t.height, t.trunk_diameter) == (ref.x, ref.y, ref.height, ref.trunk_diameter)
    assert set(np.unique(holes.primitives.seg_owner[holes.primitives.seg_owner >= 0])) == set(range(11))


def test_rotated_world_rows_lie_on_lines_at_row_angle():
    cfg = WorldConfig(row_angle=30.0, position_jitter=0.0, rows=3, trees_per_row=6, origin_x=2.0, origin_y=-1.0)
    world = generate_world(cfg)
    a = math.radians(30.0)
    along, across = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    for r in range(3):
        xy = np.array([[t.x, t.y] for t in world.trees if t.row == r])
        d = xy - xy[0]
        assert np.allclose(d @ across, 0.0, atol=1e-9)              # on one line...
        assert np.allclose(d @ along, 1.5 * np.arange(6), atol=1e-9)  # ...along row_angle
        assert np.allclose((xy - [2.0, -1.0]) @ across, 4.0 * r, atol=1e-9)
    first = world.trees[0]
    assert (first.x, first.y) == pytest.approx((2.0, -1.0))


def test_same_seed_same_world_other_seed_other_world():
    a, b = generate_world(WorldConfig(seed=7)), generate_world(WorldConfig(seed=7))
    c = generate_world(WorldConfig(seed=8))
    for name in ("seg_p0", "seg_p1", "seg_r0", "ell_center", "ell_radii"):
        assert np.array_equal(getattr(a.primitives, name), getattr(b.primitives, name))
    assert [t.height for t in a.trees] == [t.height for t in b.trees]
    assert [t.height for t in a.trees] != [t.height for t in c.trees]
    assert a.primitives.n_segments != c.primitives.n_segments or \
        not np.array_equal(a.primitives.seg_p1, c.primitives.seg_p1)


def test_leafless_trees_are_wood_only():
    world = generate_world(WorldConfig(season="leafless"))
    p = world.primitives
    assert not np.any(p.ell_material == MATERIAL_LEAF)
    assert not np.any(p.ell_owner >= 0)
    for t in world.trees:
        assert 1.5 <= t.height <= 3.0
        assert t.height == pytest.approx(top_of(p, t.id) - t.z_ground, abs=1e-9)
    assert generate_world(WorldConfig(leaf_density=0.0)).primitives.ell_owner.max() < 0


def test_sloped_ground_carries_every_primitive():
    cfg = WorldConfig(slope_deg=6.0, slope_azimuth_deg=30.0, origin_x=5.0, origin_y=3.0)
    world = generate_world(cfg)
    g = math.tan(math.radians(6.0))
    assert (world.slope_x, world.slope_y) == pytest.approx((g * math.cos(math.radians(30)), g * math.sin(math.radians(30))))
    p = world.primitives
    for t in world.trees:
        assert t.z_ground == pytest.approx(world.ground_z(t.x, t.y))
        assert t.bbox_min[2] < t.z_ground < t.bbox_min[2] + 0.1
    veg = p.ell_owner == OWNER_VEGETATION
    bottom = p.ell_center[veg, 2] - p.ell_radii[veg, 2]
    ground = world.ground_z(p.ell_center[veg, 0], p.ell_center[veg, 1])
    assert np.all(np.abs(bottom - ground) < 0.1)
    trunks = p.seg_owner == OWNER_FOREST
    assert np.allclose(p.seg_p0[trunks, 2] + 0.05, world.ground_z(p.seg_p0[trunks, 0], p.seg_p0[trunks, 1]))


def test_vegetation_near_a_fraction_of_stems(world):
    p = world.primitives
    veg = np.flatnonzero(p.ell_owner == OWNER_VEGETATION)
    tops = p.ell_center[veg, 2] + p.ell_radii[veg, 2]
    assert np.all(tops <= world.config.vegetation_height_max + 1e-9) and np.all(tops >= 0.15 - 1e-9)
    stems = np.array([[t.x, t.y] for t in world.trees])
    d = np.linalg.norm(p.ell_center[veg, None, :2] - stems[None], axis=2)
    near = d.min(axis=1) <= 0.4 + 1e-9
    trees_with = np.unique(d[near].argmin(axis=1))
    assert len(trees_with) == round(0.3 * 15)
    assert np.all(d[near].min(axis=1) >= 0.15 - 1e-9)
    assert (~near).sum() >= 1                                    # some clumps in the lanes
    assert not np.any(generate_world(WorldConfig(vegetation_fraction=0.0)).primitives.ell_owner == OWNER_VEGETATION)


def test_ground_clutter_lies_low_along_the_rows_and_moves_nothing_else():
    cluttered = generate_world(WorldConfig(ground_clutter=1.0, row_angle=20.0))
    plain = generate_world(WorldConfig(row_angle=20.0))
    assert [repr(t) for t in cluttered.trees] == [repr(t) for t in plain.trees]   # truth unchanged
    p, q = cluttered.primitives, plain.primitives
    for name, owner in (("seg", p.seg_owner), ("ell", p.ell_owner)):
        mine, theirs = owner != OWNER_VEGETATION, getattr(q, name + "_owner") != OWNER_VEGETATION
        for field in ("_p0", "_center"):
            if hasattr(p, name + field):
                assert np.array_equal(getattr(p, name + field)[mine], getattr(q, name + field)[theirs])
    # Clutter comes after the plain world's vegetation clumps.
    clumps = np.count_nonzero(q.ell_owner == OWNER_VEGETATION)
    ells = np.flatnonzero(p.ell_owner == OWNER_VEGETATION)[clumps:]
    segs = np.flatnonzero(p.seg_owner == OWNER_VEGETATION)
    assert len(segs) > 0 and len(ells) > 100
    seg_top = np.maximum(p.seg_p0[segs, 2] + p.seg_r0[segs], p.seg_p1[segs, 2] + p.seg_r1[segs])
    assert np.all(seg_top <= 0.03)                                   # the drip line lies on the ground
    assert np.all(p.ell_center[ells, 2] + p.ell_radii[ells, 2] <= 0.16)   # clods and tufts stay low
    origin, along, across = row_frame(cluttered.config)
    spacing = cluttered.config.row_spacing
    v = (np.concatenate([p.ell_center[ells, :2], p.seg_p0[segs, :2]]) - origin) @ across
    assert np.all(np.abs(v - np.round(v / spacing) * spacing) <= 0.5 + 1e-9)   # within 0.5 m of a row line


def _distance_outside_rectangle(world, xy):
    origin, along, across = row_frame(world.config)
    u0, u1, v0, v1 = orchard_rectangle_uv(world.config)
    u, v = (xy - origin) @ along, (xy - origin) @ across
    return np.hypot(np.maximum(np.maximum(u0 - u, u - u1), 0), np.maximum(np.maximum(v0 - v, v - v1), 0))


def test_forest_band_beyond_forest_distance(world):
    p = world.primitives
    cfg = world.config
    seg = p.seg_owner == OWNER_FOREST
    ell = p.ell_owner == OWNER_FOREST
    assert seg.sum() > 20
    assert set(np.unique(p.seg_material[seg])) == {MATERIAL_FOREST_BARK}
    assert set(np.unique(p.ell_material[ell])) == {MATERIAL_FOREST_LEAF}
    trunk_d = _distance_outside_rectangle(world, p.seg_p0[seg, :2])
    assert trunk_d.min() >= cfg.forest_distance and trunk_d.max() <= cfg.forest_distance + cfg.forest_depth
    # Crowns keep clear of the forest_distance gap too (checked at their nearest xy reach).
    reach = _distance_outside_rectangle(world, p.ell_center[ell, :2]) - p.ell_radii[ell, :2].max(axis=1)
    assert reach.min() >= cfg.forest_distance - 1e-6
    tops = p.ell_center[ell, 2] + p.ell_radii[ell, 2]
    assert tops.min() >= 2.5 and tops.max() <= 12.0 + 1e-9
    assert not np.any(generate_world(WorldConfig(forest=False)).primitives.seg_owner == OWNER_FOREST)


def test_corners_and_bounds(world):
    c = world.orchard_corners
    assert c.shape == (4, 2)
    assert c.min(axis=0) == pytest.approx([-0.75, -2.0]) and c.max(axis=0) == pytest.approx([6.75, 10.0])
    assert world.bounds_min == pytest.approx([-5.75, -7.0, 0.0])
    assert world.bounds_max == pytest.approx([11.75, 15.0, 8.0])
    sloped = generate_world(WorldConfig(slope_deg=5.0, row_angle=90.0))
    lo, hi = sloped.bounds_min, sloped.bounds_max
    corners_z = sloped.ground_z(np.array([lo[0], hi[0]]), np.array([lo[1], hi[1]]))
    assert lo[2] == pytest.approx(corners_z.min()) and hi[2] == pytest.approx(corners_z.max() + 8.0)
    assert sloped.trees[1].y > sloped.trees[0].y              # rows at 90 deg run along +y


def test_large_world_generates_and_meshes_quickly():
    t0 = time.perf_counter()
    world = generate_world(WorldConfig(rows=10, trees_per_row=30))
    t1 = time.perf_counter()
    mesh = build_mesh(world)
    t2 = time.perf_counter()
    print("10x30 world: %d trees, generate %.2f s, mesh %.2f s, %d triangles"
          % (len(world.trees), t1 - t0, t2 - t1, mesh.n_triangles))
    assert len(world.trees) == 300 and world.trees[-1].id == 299
    assert t2 - t0 < 60.0
