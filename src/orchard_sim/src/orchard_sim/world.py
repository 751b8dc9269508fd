"""Data model of a simulated orchard: trees with ground truth and the primitives they are made of.

Every length is in metres, in the ``map`` frame (REP-105: x east, y north, z up). The geometry is a
set of analytic primitives, which the collision checker uses directly and ``mesh.py`` tessellates
into triangles for the ray-casting camera:

* segments: cone frustums from ``p0`` (radius ``r0``) to ``p1`` (radius ``r1``), for stems,
  branches, twigs and forest trunks;
* ellipsoids: axis-aligned, for leaf clumps, ground vegetation and forest crowns;
* the ground: the plane ``z = slope_x * x + slope_y * y``.

Each primitive has an owner (a tree id >= 0, or one of the OWNER_* codes) and a material.
"""
from dataclasses import dataclass, field
from typing import List

import numpy as np

# Owners of geometry that is not an orchard tree.
OWNER_GROUND = -1
OWNER_FOREST = -2
OWNER_VEGETATION = -3

# Materials: they choose the albedo and texture of the simulated colour camera.
MATERIAL_GROUND = 0
MATERIAL_BARK = 1
MATERIAL_LEAF = 2
MATERIAL_VEGETATION = 3
MATERIAL_FOREST_BARK = 4
MATERIAL_FOREST_LEAF = 5
MATERIAL_NAMES = {
    MATERIAL_GROUND: "ground", MATERIAL_BARK: "bark", MATERIAL_LEAF: "leaf",
    MATERIAL_VEGETATION: "vegetation", MATERIAL_FOREST_BARK: "forest bark",
    MATERIAL_FOREST_LEAF: "forest leaf",
}

# Kinds of segment, for readable collision messages ("tree 3 trunk").
SEGMENT_TRUNK = 0
SEGMENT_BRANCH = 1
SEGMENT_TWIG = 2
SEGMENT_NAMES = {SEGMENT_TRUNK: "trunk", SEGMENT_BRANCH: "branch", SEGMENT_TWIG: "twig"}


@dataclass
class TreeTruth:
    """Ground truth of one orchard tree (what the paper measured by hand, section 8)."""
    id: int
    row: int                  # row index, 0 = first row
    index_in_row: int         # position along the row, 0 = first planting slot
    x: float                  # stem at ground level (m, map)
    y: float
    z_ground: float           # ground height at the stem (m)
    height: float             # ground to highest point of any of its primitives (m)
    trunk_diameter: float     # stem diameter 0.3 m above the ground (m)
    crown_width: float        # widest horizontal extent of all its primitives (m)
    bbox_min: np.ndarray      # (3,) axis-aligned box of all its primitives (m, map)
    bbox_max: np.ndarray


@dataclass
class Primitives:
    """Struct-of-arrays geometry; N segments and M ellipsoids."""
    seg_p0: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    seg_p1: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    seg_r0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    seg_r1: np.ndarray = field(default_factory=lambda: np.zeros(0))
    seg_owner: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int32))
    seg_kind: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int32))
    seg_material: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int32))
    ell_center: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    ell_radii: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    ell_owner: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int32))
    ell_material: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int32))

    @property
    def n_segments(self):
        return len(self.seg_r0)

    @property
    def n_ellipsoids(self):
        return len(self.ell_owner)


@dataclass
class World:
    """A generated orchard: its parameters, trees, geometry and bounds."""
    config: object                      # the WorldConfig it was generated from
    trees: List[TreeTruth]
    primitives: Primitives
    slope_x: float = 0.0                # ground plane z = slope_x * x + slope_y * y
    slope_y: float = 0.0
    orchard_corners: np.ndarray = field(default_factory=lambda: np.zeros((4, 2)))  # (4, 2) planted rectangle, map xy
    bounds_min: np.ndarray = field(default_factory=lambda: np.zeros(3))  # where the drone may fly (m, map)
    bounds_max: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def ground_z(self, x, y):
        """Ground height (m) at map coordinates x, y (scalars or arrays)."""
        return self.slope_x * np.asarray(x, dtype=float) + self.slope_y * np.asarray(y, dtype=float)

    def tree(self, tree_id):
        for t in self.trees:
            if t.id == tree_id:
                return t
        raise KeyError("no tree with id %d" % tree_id)
