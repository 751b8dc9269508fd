"""Triangle mesh of a World, for the ray-casting camera (Embree) and for frame ground truth.

``build_mesh(world)`` tessellates every primitive of ``world.py``; each triangle keeps the owner
and material of its primitive and a base albedo, so one ray hit tells what was seen and its colour.
"""
from dataclasses import dataclass

import numpy as np

from .world import (MATERIAL_BARK, MATERIAL_FOREST_BARK, MATERIAL_FOREST_LEAF, MATERIAL_GROUND,
                    MATERIAL_LEAF, MATERIAL_VEGETATION, OWNER_GROUND)


@dataclass
class Mesh:
    vertices: np.ndarray       # (V, 3) float32, map frame (m)
    triangles: np.ndarray      # (T, 3) int32 vertex indices, counter-clockwise seen from outside
    tri_owner: np.ndarray      # (T,) int32: tree id >= 0 or world.OWNER_* code
    tri_material: np.ndarray   # (T,) int32: world.MATERIAL_* code
    tri_albedo: np.ndarray     # (T, 3) float32 in [0, 1]: base RGB colour, per-primitive variation included
    vertex_owner: np.ndarray   # (V,) int32: owner of each vertex (a tree's vertices give its 2D box)

    @property
    def n_triangles(self):
        return len(self.triangles)


# --- tessellation -------------------------------------------------------------------------------
# Base albedo (linear RGB) per material and the spread of its per-primitive variation.
_BARK_BROWN = np.array([0.36, 0.26, 0.18])
_BARK_GREY = np.array([0.40, 0.38, 0.35])
_LEAF_GREENS = (np.array([0.16, 0.40, 0.10]), np.array([0.30, 0.46, 0.14]))   # per-tree mix
_VEGETATION = (np.array([0.42, 0.48, 0.16]), np.array([0.55, 0.55, 0.22]))
_FOREST_BARK = np.array([0.20, 0.16, 0.12])
_FOREST_LEAF = (np.array([0.07, 0.20, 0.07]), np.array([0.13, 0.27, 0.09]))
_GROUND = (np.array([0.30, 0.36, 0.16]), np.array([0.40, 0.34, 0.22]))        # grass .. earth
# Inward radial jitter of ellipsoid vertices (fraction of the radius) by material: organic
# clumps that never poke outside the analytic ellipsoid the truth and collisions use.
_JITTER = {MATERIAL_LEAF: 0.22, MATERIAL_VEGETATION: 0.18, MATERIAL_FOREST_LEAF: 0.12}
GROUND_MARGIN = 10.0     # m of ground beyond the farthest geometry (forest) and the flight bounds
GROUND_CELLS_MAX = 120   # ground cells per side, at most
GROUND_CELL_MIN = 2.0    # m, smallest ground cell (the ground is planar: cells only carry colour)

_ICOSPHERES = {}


def icosphere(subdivisions=1):
    """(vertices (V, 3) unit, faces (F, 3) outward CCW) with a vertex exactly at the north pole.

    The pole vertex makes a clump's mesh top equal to its ellipsoid top, i.e. to the tree height.
    """
    if subdivisions in _ICOSPHERES:
        return _ICOSPHERES[subdivisions]
    z = 1.0 / np.sqrt(5.0)
    r = 2.0 / np.sqrt(5.0)
    k = np.arange(5)
    upper = np.column_stack([r * np.cos(k * 2 * np.pi / 5), r * np.sin(k * 2 * np.pi / 5), np.full(5, z)])
    lower = np.column_stack([r * np.cos((k + 0.5) * 2 * np.pi / 5), r * np.sin((k + 0.5) * 2 * np.pi / 5),
                             np.full(5, -z)])
    verts = [np.array([0.0, 0.0, 1.0])] + list(upper) + list(lower) + [np.array([0.0, 0.0, -1.0])]
    faces = []
    for i in range(5):
        u0, u1 = 1 + i, 1 + (i + 1) % 5
        l0, l1 = 6 + i, 6 + (i + 1) % 5
        faces += [(0, u0, u1), (u0, l0, u1), (u1, l0, l1), (11, l1, l0)]
    for _ in range(subdivisions):
        midpoint = {}
        new_faces = []

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in midpoint:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                midpoint[key] = len(verts) - 1
            return midpoint[key]

        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new_faces += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new_faces
    v = np.array(verts)
    f = np.array(faces, dtype=np.int64)
    # Make every face counter-clockwise seen from outside.
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    flip = np.sum(n * v[f].mean(axis=1), axis=1) < 0
    f[flip] = f[flip][:, [0, 2, 1]]
    _ICOSPHERES[subdivisions] = (v, f)
    return v, f


def _tubes(p0, p1, r0, r1, sides):
    """Vertices (N*2*sides, 3) and faces of frustum tubes: side quads plus a fan cap at p1."""
    n = len(r0)
    axis = p1 - p0
    length = np.linalg.norm(axis, axis=1, keepdims=True)
    axis = np.where(length > 1e-9, axis / np.maximum(length, 1e-12), [0.0, 0.0, 1.0])
    helper = np.where(np.abs(axis[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(axis, e1)
    ang = np.arange(sides) * (2 * np.pi / sides)
    ring = np.cos(ang)[None, :, None] * e1[:, None, :] + np.sin(ang)[None, :, None] * e2[:, None, :]
    bottom = p0[:, None, :] + r0[:, None, None] * ring
    top = p1[:, None, :] + r1[:, None, None] * ring
    verts = np.concatenate([bottom, top], axis=1).reshape(-1, 3)     # per tube: sides bottom, sides top
    i = np.arange(sides)
    j = (i + 1) % sides
    # (e1, e2, axis) is right-handed, so bottom i -> bottom j -> top j runs counter-clockwise outside.
    side = np.concatenate([np.stack([i, j, sides + j], 1), np.stack([i, sides + j, sides + i], 1)])
    c = np.arange(1, sides - 1)
    cap = np.stack([np.full(sides - 2, sides), sides + c, sides + c + 1], 1)
    local = np.concatenate([side, cap])
    faces = local[None, :, :] + (2 * sides * np.arange(n))[:, None, None]
    return verts, faces.reshape(-1, 3), len(local)


def _ellipsoids(center, radii, material, subdivisions, rng):
    """Vertices and faces of icospheres scaled by the radii, clump materials jittered inwards."""
    unit, local = icosphere(subdivisions)
    m, nv = len(center), len(unit)
    amp = np.zeros(m)
    for mat, a in _JITTER.items():
        amp[material == mat] = a
    scale = 1.0 - amp[:, None] * rng.uniform(0.0, 1.0, (m, nv))
    scale[:, 0] = 1.0     # the pole vertex stays on the ellipsoid top
    verts = center[:, None, :] + radii[:, None, :] * unit[None, :, :] * scale[:, :, None]
    faces = local[None, :, :] + (nv * np.arange(m))[:, None, None]
    return verts.reshape(-1, 3), faces.reshape(-1, 3), len(local), nv


def ground_extent(world):
    """(x0, y0, x1, y1) the ground mesh covers: flight bounds and all geometry, plus a margin."""
    lo = [world.bounds_min[:2]]
    hi = [world.bounds_max[:2]]
    p = world.primitives
    if p.n_segments:
        lo.append(np.minimum(p.seg_p0, p.seg_p1)[:, :2].min(axis=0))
        hi.append(np.maximum(p.seg_p0, p.seg_p1)[:, :2].max(axis=0))
    if p.n_ellipsoids:
        lo.append((p.ell_center - p.ell_radii)[:, :2].min(axis=0))
        hi.append((p.ell_center + p.ell_radii)[:, :2].max(axis=0))
    cfg = world.config
    # Without a forest, still show ground as far as the forest would have been.
    margin = GROUND_MARGIN + (0.0 if getattr(cfg, "forest", True) else
                              getattr(cfg, "forest_distance", 0.0) + getattr(cfg, "forest_depth", 0.0))
    lo = np.min(lo, axis=0) - margin
    hi = np.max(hi, axis=0) + margin
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def _ground(world):
    """Vertices and faces (two triangles per cell, normal up) of the ground plane grid, and cell count."""
    x0, y0, x1, y1 = ground_extent(world)
    cell = max(GROUND_CELL_MIN, max(x1 - x0, y1 - y0) / GROUND_CELLS_MAX)
    nx = max(1, int(np.ceil((x1 - x0) / cell)))
    ny = max(1, int(np.ceil((y1 - y0) / cell)))
    gx = np.linspace(x0, x1, nx + 1)
    gy = np.linspace(y0, y1, ny + 1)
    xx, yy = np.meshgrid(gx, gy, indexing="ij")
    verts = np.column_stack([xx.ravel(), yy.ravel(), world.ground_z(xx.ravel(), yy.ravel())])
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    a = (i * (ny + 1) + j).ravel()
    b, c, d = a + (ny + 1), a + (ny + 1) + 1, a + 1          # (i+1, j), (i+1, j+1), (i, j+1)
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return verts, faces, nx * ny


def _mix(colours, t):
    lo, hi = colours
    return lo[None, :] + t[:, None] * (hi - lo)[None, :]


def _albedo(owner, material, rng, n_trees):
    """Per-primitive base colours: per-tree tint for bark and leaves, per-primitive brightness."""
    n = len(owner)
    tree_bark = rng.uniform(0.0, 1.0, n_trees + 1)     # brown .. grey, one per tree
    tree_leaf = rng.uniform(0.0, 1.0, n_trees + 1)     # dark .. light green, one per tree
    col = np.zeros((n, 3))
    tree = np.clip(owner, 0, n_trees)
    bark = material == MATERIAL_BARK
    col[bark] = _BARK_BROWN + tree_bark[tree[bark], None] * (_BARK_GREY - _BARK_BROWN)
    leaf = material == MATERIAL_LEAF
    col[leaf] = _mix(_LEAF_GREENS, np.clip(tree_leaf[tree[leaf]] + rng.normal(0, 0.1, leaf.sum()), 0, 1))
    veg = material == MATERIAL_VEGETATION
    col[veg] = _mix(_VEGETATION, rng.uniform(0, 1, veg.sum()))
    col[material == MATERIAL_FOREST_BARK] = _FOREST_BARK
    fl = material == MATERIAL_FOREST_LEAF
    col[fl] = _mix(_FOREST_LEAF, rng.uniform(0, 1, fl.sum()))
    col *= rng.uniform(0.9, 1.1, (n, 1))               # per-primitive brightness
    return np.clip(col, 0.0, 1.0)


def build_mesh(world, segment_sides=8, ellipsoid_subdivisions=1):
    """Triangle Mesh of every primitive of `world` and of its ground; deterministic per world seed.

    Order of the triangles: segments, ellipsoids, ground. Segments become ``segment_sides``-sided
    tubes (3 * sides - 2 triangles), ellipsoids icospheres (20 * 4**subdivisions triangles).
    """
    if segment_sides < 3:
        raise ValueError("segment_sides must be >= 3, got %r" % segment_sides)
    if ellipsoid_subdivisions < 0:
        raise ValueError("ellipsoid_subdivisions must be >= 0, got %r" % ellipsoid_subdivisions)
    seed = int(getattr(world.config, "seed", 0))
    rng = np.random.default_rng([seed, 10])
    p = world.primitives
    n_trees = max([t.id for t in world.trees], default=-1) + 1

    sv, sf, seg_tris = _tubes(p.seg_p0, p.seg_p1, p.seg_r0, p.seg_r1, segment_sides)
    ev, ef, ell_tris, ell_verts = _ellipsoids(p.ell_center, p.ell_radii, p.ell_material,
                                              ellipsoid_subdivisions, rng)
    gv, gf, n_cells = _ground(world)

    seg_albedo = _albedo(p.seg_owner, p.seg_material, rng, n_trees)
    ell_albedo = _albedo(p.ell_owner, p.ell_material, rng, n_trees)
    cell_albedo = _mix(_GROUND, rng.uniform(0.0, 1.0, n_cells)) * rng.uniform(0.92, 1.08, (n_cells, 1))

    n_sv, n_ev = len(sv), len(ev)
    vertices = np.concatenate([sv, ev, gv]).astype(np.float32)
    triangles = np.concatenate([sf, ef + n_sv, gf + n_sv + n_ev]).astype(np.int32)
    tri_owner = np.concatenate([np.repeat(p.seg_owner, seg_tris), np.repeat(p.ell_owner, ell_tris),
                                np.full(len(gf), OWNER_GROUND)]).astype(np.int32)
    tri_material = np.concatenate([np.repeat(p.seg_material, seg_tris), np.repeat(p.ell_material, ell_tris),
                                   np.full(len(gf), MATERIAL_GROUND)]).astype(np.int32)
    tri_albedo = np.concatenate([np.repeat(seg_albedo, seg_tris, axis=0), np.repeat(ell_albedo, ell_tris, axis=0),
                                 np.tile(cell_albedo, (2, 1))]).astype(np.float32)
    vertex_owner = np.concatenate([np.repeat(p.seg_owner, 2 * segment_sides), np.repeat(p.ell_owner, ell_verts),
                                   np.full(len(gv), OWNER_GROUND)]).astype(np.int32)
    return Mesh(vertices=vertices, triangles=triangles, tri_owner=tri_owner, tri_material=tri_material,
                tri_albedo=np.clip(tri_albedo, 0.0, 1.0), vertex_owner=vertex_owner)
