"""Small hand-made meshes and worlds for the camera tests (walls, ground, tapered trees).

Exact geometry keeps the expected depths and boxes computable by hand.
"""
import math

import numpy as np

from orchard_sim import world as W
from orchard_sim.mesh import Mesh
from orchard_sim.world import Primitives, TreeTruth, World

ALBEDO = {W.MATERIAL_GROUND: (0.35, 0.45, 0.2), W.MATERIAL_BARK: (0.35, 0.25, 0.17),
          W.MATERIAL_LEAF: (0.2, 0.45, 0.15), W.MATERIAL_VEGETATION: (0.3, 0.5, 0.2),
          W.MATERIAL_FOREST_BARK: (0.3, 0.25, 0.2), W.MATERIAL_FOREST_LEAF: (0.15, 0.35, 0.15)}


def _part(vertices, triangles, owner, material):
    vertices = np.asarray(vertices, dtype=np.float32)
    triangles = np.asarray(triangles, dtype=np.int32)
    t = len(triangles)
    return Mesh(vertices=vertices, triangles=triangles,
                tri_owner=np.full(t, owner, np.int32), tri_material=np.full(t, material, np.int32),
                tri_albedo=np.tile(np.asarray(ALBEDO[material], np.float32), (t, 1)),
                vertex_owner=np.full(len(vertices), owner, np.int32))


def merge(*parts):
    offset = np.cumsum([0] + [len(p.vertices) for p in parts[:-1]])
    return Mesh(vertices=np.concatenate([p.vertices for p in parts]),
                triangles=np.concatenate([p.triangles + o for p, o in zip(parts, offset)]).astype(np.int32),
                tri_owner=np.concatenate([p.tri_owner for p in parts]),
                tri_material=np.concatenate([p.tri_material for p in parts]),
                tri_albedo=np.concatenate([p.tri_albedo for p in parts]),
                vertex_owner=np.concatenate([p.vertex_owner for p in parts]))


def wall_x(x, y0, y1, z0, z1, owner=W.OWNER_FOREST, material=W.MATERIAL_FOREST_BARK):
    """A rectangle in the plane x = const."""
    v = [(x, y0, z0), (x, y1, z0), (x, y1, z1), (x, y0, z1)]
    return _part(v, [(0, 1, 2), (0, 2, 3)], owner, material)


def ground(half=50.0, z=0.0):
    v = [(-half, -half, z), (half, -half, z), (half, half, z), (-half, half, z)]
    return _part(v, [(0, 1, 2), (0, 2, 3)], W.OWNER_GROUND, W.MATERIAL_GROUND)


def frustum(p0, p1, r0, r1, owner, material, n=12):
    """Closed cone frustum between points p0 and p1 (vertical only: p1 straight above p0)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    a = np.linspace(0, 2 * math.pi, n, endpoint=False)
    ring = np.stack([np.cos(a), np.sin(a), np.zeros(n)], 1)
    v = np.concatenate([p0 + r0 * ring, p1 + r1 * ring, [p0, p1]])
    tris = []
    for i in range(n):
        j = (i + 1) % n
        tris += [(i, j, n + j), (i, n + j, n + i), (2 * n, j, i), (2 * n + 1, n + i, n + j)]
    return _part(v, tris, owner, material)


def ellipsoid(center, radii, owner, material, n_lat=8, n_lon=12):
    c, r = np.asarray(center, float), np.asarray(radii, float)
    v = [c + r * (0, 0, 1)]
    for i in range(1, n_lat):
        th = math.pi * i / n_lat
        for j in range(n_lon):
            ph = 2 * math.pi * j / n_lon
            v.append(c + r * (math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)))
    v.append(c + r * (0, 0, -1))
    tris = []
    for j in range(n_lon):
        tris.append((0, 1 + j, 1 + (j + 1) % n_lon))
    for i in range(n_lat - 2):
        for j in range(n_lon):
            a, b = 1 + i * n_lon + j, 1 + i * n_lon + (j + 1) % n_lon
            tris += [(a, a + n_lon, b), (b, a + n_lon, b + n_lon)]
    last = len(v) - 1
    for j in range(n_lon):
        a, b = 1 + (n_lat - 2) * n_lon + j, 1 + (n_lat - 2) * n_lon + (j + 1) % n_lon
        tris.append((a, last, b))
    return _part(v, tris, owner, material)


def tree(tree_id, x, y, height=2.5, trunk_r=0.06, crown_r=0.6):
    """A tapered trunk to 60 % of the height and an ellipsoid crown reaching ``height``."""
    crown_rz = 0.3 * height
    trunk = frustum((x, y, 0.0), (x, y, 0.6 * height), trunk_r, 0.6 * trunk_r, tree_id, W.MATERIAL_BARK)
    crown = ellipsoid((x, y, height - crown_rz), (crown_r, crown_r, crown_rz), tree_id, W.MATERIAL_LEAF)
    return merge(trunk, crown)


def tree_truth(tree_id, x, y, height=2.5, trunk_r=0.06, crown_r=0.6):
    return TreeTruth(id=tree_id, row=0, index_in_row=tree_id, x=x, y=y, z_ground=0.0, height=height,
                     trunk_diameter=2 * trunk_r, crown_width=2 * crown_r,
                     bbox_min=np.array([x - crown_r, y - crown_r, 0.0]),
                     bbox_max=np.array([x + crown_r, y + crown_r, height]))


def world_of(trees):
    return World(config=None, trees=list(trees), primitives=Primitives())


def look_from(x, y, z, yaw=0.0, pitch=0.0):
    """Optical frame pose of a camera at (x, y, z) looking along yaw, pitched down by pitch."""
    from orchard_sim import camera_model as cm
    cfg = cm.CameraConfig(mount_x=0.0, mount_z=0.0)
    return cm.T_map_base(x, y, z, yaw) @ cm.T_base_camera_link(pitch, cfg) @ cm.T_link_depth_optical()


def big_mesh(n_trees=40, seed=1):
    """A ground, a forest wall and ``n_trees`` dense trees (~50k triangles), for timing."""
    rng = np.random.default_rng(seed)
    parts = [ground(), wall_x(30.0, -40, 40, 0, 12)]
    for i in range(n_trees):
        x, y = 2.0 + 3.0 * (i % 8), -8.0 + 4.0 * (i // 8)
        parts.append(merge(frustum((x, y, 0), (x, y, 1.5), 0.06, 0.04, i, W.MATERIAL_BARK, n=16),
                           ellipsoid((x, y, 2.0), (0.6, 0.6, 0.6) * rng.uniform(0.8, 1.2, 3), i,
                                     W.MATERIAL_LEAF, n_lat=24, n_lon=24)))
    return merge(*parts)
