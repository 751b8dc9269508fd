"""Triangle mesh of a World, for the ray-casting camera (Embree) and for frame ground truth.

``build_mesh(world)`` tessellates every primitive of ``world.py``; each triangle keeps the owner
and material of its primitive and a base albedo, so one ray hit tells what was seen and its colour.
"""
from dataclasses import dataclass

import numpy as np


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
