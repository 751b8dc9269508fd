"""build_mesh: triangle counts, owners and materials, winding, vertices inside their tree's box."""
import numpy as np
import pytest

from orchard_sim.mesh import build_mesh, ground_extent, icosphere
from orchard_sim.orchard import generate_world
from orchard_sim.world import (MATERIAL_BARK, MATERIAL_FOREST_BARK, MATERIAL_FOREST_LEAF, MATERIAL_GROUND,
                               MATERIAL_LEAF, MATERIAL_VEGETATION, OWNER_FOREST, OWNER_GROUND,
                               OWNER_VEGETATION)
from orchard_sim.world_config import WorldConfig


@pytest.fixture(scope="module")
def world():
    return generate_world(WorldConfig())


@pytest.fixture(scope="module")
def mesh(world):
    return build_mesh(world)


def n_ground_triangles(mesh):
    return int((mesh.tri_owner == OWNER_GROUND).sum())


def test_triangle_counts_follow_the_primitives(world, mesh):
    p = world.primitives
    ground = n_ground_triangles(mesh)
    assert mesh.n_triangles == p.n_segments * (3 * 8 - 2) + p.n_ellipsoids * 80 + ground
    assert ground >= 2 and ground % 2 == 0
    assert 30000 <= mesh.n_triangles <= 80000
    coarse = build_mesh(world, segment_sides=6, ellipsoid_subdivisions=0)
    assert coarse.n_triangles == p.n_segments * 16 + p.n_ellipsoids * 20 + ground
    assert len(coarse.vertices) == p.n_segments * 12 + p.n_ellipsoids * 12 + (len(mesh.vertices) -
                                                                               p.n_segments * 16 - p.n_ellipsoids * 42)
    assert mesh.triangles.dtype == np.int32 and mesh.vertices.dtype == np.float32
    assert mesh.triangles.min() == 0 and mesh.triangles.max() == len(mesh.vertices) - 1


def test_icosphere_is_unit_closed_and_has_a_pole_vertex():
    for k, n in ((0, 20), (1, 80), (2, 320)):
        v, f = icosphere(k)
        assert len(f) == n and len(v) == 10 * 4 ** k + 2
        assert np.allclose(np.linalg.norm(v, axis=1), 1.0)
        assert np.array_equal(v[0], [0.0, 0.0, 1.0])
        edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        _, counts = np.unique(edges, axis=0, return_counts=True)
        assert np.all(counts == 2)                     # closed: every edge shared by two faces


def test_owners_and_materials_are_consistent(world, mesh):
    o, m = mesh.tri_owner, mesh.tri_material
    assert set(np.unique(m[o >= 0])) == {MATERIAL_BARK, MATERIAL_LEAF}
    assert set(np.unique(m[o == OWNER_GROUND])) == {MATERIAL_GROUND}
    assert set(np.unique(m[o == OWNER_VEGETATION])) == {MATERIAL_VEGETATION}
    assert set(np.unique(m[o == OWNER_FOREST])) == {MATERIAL_FOREST_BARK, MATERIAL_FOREST_LEAF}
    assert set(np.unique(o[o >= 0])) == {t.id for t in world.trees}
    # A vertex's owner is the owner of every triangle using it.
    assert np.all(mesh.vertex_owner[mesh.triangles] == o[:, None])
    p = world.primitives
    assert (o == 3).sum() == ((p.seg_owner == 3).sum() * 22 + (p.ell_owner == 3).sum() * 80)


def test_tree_vertices_lie_in_its_box_and_reach_its_height(world, mesh):
    for t in world.trees:
        v = mesh.vertices[mesh.vertex_owner == t.id].astype(float)
        assert len(v) > 100
        assert np.all(v >= t.bbox_min - 1e-4) and np.all(v <= t.bbox_max + 1e-4)
        # The pole vertex of the top clump makes the mesh top the true height.
        assert v[:, 2].max() - t.z_ground == pytest.approx(t.height, abs=1e-4)


def test_leafless_mesh_top_is_within_a_tip_radius_of_the_height():
    world = generate_world(WorldConfig(season="leafless"))
    mesh = build_mesh(world)
    assert not np.any(mesh.tri_material == MATERIAL_LEAF)
    for t in world.trees:
        top = mesh.vertices[mesh.vertex_owner == t.id, 2].max() - t.z_ground
        assert t.height - 0.01 <= top <= t.height + 1e-4


def test_faces_point_outwards(world, mesh):
    v = mesh.vertices.astype(float)
    f = mesh.triangles
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    centre = v[f].mean(axis=1)
    p = world.primitives
    n_seg_tris = p.n_segments * 22
    ell = np.arange(n_seg_tris, n_seg_tris + p.n_ellipsoids * 80)
    assert np.all(np.sum(n[ell] * (centre[ell] - p.ell_center[(ell - n_seg_tris) // 80]), axis=1) > 0)
    seg = np.arange(n_seg_tris)
    k = seg // 22
    a, d = p.seg_p0[k], p.seg_p1[k] - p.seg_p0[k]
    t = np.sum((centre[seg] - a) * d, axis=1) / np.sum(d * d, axis=1)
    side = seg % 22 < 16
    radial = centre[seg] - (a + t[:, None] * d)
    assert np.all(np.sum(n[seg][side] * radial[side], axis=1) > 0)
    assert np.all(np.sum(n[seg][~side] * d[~side], axis=1) > 0)          # top caps face up the axis
    assert np.all(n[mesh.tri_owner == OWNER_GROUND, 2] > 0)


def test_ground_covers_bounds_and_forest(world, mesh):
    g = mesh.vertices[mesh.vertex_owner == OWNER_GROUND].astype(float)
    lo, hi = g.min(axis=0), g.max(axis=0)
    p = world.primitives
    forest = p.ell_owner == OWNER_FOREST
    assert np.all(lo[:2] <= world.bounds_min[:2]) and np.all(hi[:2] >= world.bounds_max[:2])
    assert np.all(lo[:2] <= (p.ell_center[forest] - p.ell_radii[forest])[:, :2].min(axis=0))
    assert np.all(hi[:2] >= (p.ell_center[forest] + p.ell_radii[forest])[:, :2].max(axis=0))
    assert ground_extent(world) == pytest.approx((lo[0], lo[1], hi[0], hi[1]), abs=1e-3)
    sloped = generate_world(WorldConfig(slope_deg=8.0, slope_azimuth_deg=45.0))
    gm = build_mesh(sloped)
    gv = gm.vertices[gm.vertex_owner == OWNER_GROUND].astype(float)
    assert np.allclose(gv[:, 2], sloped.ground_z(gv[:, 0], gv[:, 1]), atol=1e-4)


def test_albedo_by_material_deterministic_and_varied(world, mesh):
    a = mesh.tri_albedo
    assert a.shape == (mesh.n_triangles, 3) and a.min() >= 0.0 and a.max() <= 1.0
    assert np.array_equal(a, build_mesh(world).tri_albedo)
    assert np.array_equal(mesh.vertices, build_mesh(generate_world(WorldConfig())).vertices)
    leaf = a[mesh.tri_material == MATERIAL_LEAF]
    assert np.all(leaf[:, 1] > leaf[:, 0]) and np.all(leaf[:, 1] > leaf[:, 2])      # green
    bark = a[mesh.tri_material == MATERIAL_BARK]
    assert np.all(bark[:, 0] >= bark[:, 2])                                         # brown / grey
    forest_leaf = a[mesh.tri_material == MATERIAL_FOREST_LEAF]
    assert forest_leaf[:, 1].mean() < leaf[:, 1].mean()                            # darker greens
    # Leaves differ from tree to tree; ground cells differ from cell to cell.
    per_tree = [a[(mesh.tri_owner == t.id) & (mesh.tri_material == MATERIAL_LEAF)].mean(axis=0)
                for t in world.trees]
    assert np.std(np.array(per_tree)[:, 1]) > 0.005
    assert len(np.unique(a[mesh.tri_owner == OWNER_GROUND], axis=0)) > 10
    other = build_mesh(generate_world(WorldConfig(seed=3)))
    assert not np.array_equal(other.tri_albedo[:100], a[:100])


def test_clump_vertices_jitter_inside_their_ellipsoid(world, mesh):
    p = world.primitives
    start = p.n_segments * 16
    v = mesh.vertices[start:start + p.n_ellipsoids * 42].astype(float).reshape(-1, 42, 3)
    q = np.linalg.norm((v - p.ell_center[:, None]) / p.ell_radii[:, None], axis=2)
    assert np.all(q <= 1.0 + 1e-4)
    leaf = p.ell_material == MATERIAL_LEAF
    assert q[leaf].min() < 0.9                          # leaf clumps really are jittered
    assert np.allclose(q[:, 0], 1.0, atol=1e-4)         # pole vertices stay on the surface
