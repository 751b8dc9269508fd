"""Which side of its row a view saw a tree from, and a crown width from more than one side
(beyond the paper; ROS-free).

PCP's crown width is twice the widest horizontal reach from the stem that a view shows: across the
view and toward the camera, never away from it. Seen from both lanes of its row, a tree's widest
reach is on the side whose views read widest, so the crown width is that side's (the mean of the
views from both would halve a one-sided branch). Sides come from the row's direction (the mapped
trees of the row) and the camera's position: without a map, or a row of one tree, every view counts
as one side.
"""
import math

import numpy as np


def row_directions(map_trees):
    """{row: unit (2,) direction} of every row with two trees or more (principal axis of its stems)."""
    by_row = {}
    for t in map_trees or ():
        if t.row >= 0 and math.isfinite(t.x) and math.isfinite(t.y):
            by_row.setdefault(t.row, []).append((t.x, t.y))
    out = {}
    for row, pts in by_row.items():
        if len(pts) < 2:
            continue
        p = np.asarray(pts, dtype=np.float64)
        _, _, vt = np.linalg.svd(p - p.mean(axis=0), full_matrices=False)
        out[row] = vt[0] / np.linalg.norm(vt[0])
    return out


def side_of(tree_xy, row_direction, camera_xy):
    """+1 / -1: the side of the row line through the tree the camera was on; 0 when unknown."""
    if row_direction is None or camera_xy is None:
        return 0
    dx, dy = camera_xy[0] - tree_xy[0], camera_xy[1] - tree_xy[1]
    cross = row_direction[0] * dy - row_direction[1] * dx
    if not math.isfinite(cross) or cross == 0.0:
        return 0
    return 1 if cross > 0 else -1


def widest_side(values, sides):
    """Indices of the values of the side (+1 / -1) whose mean is largest when views from both sides
    are there; of all of them otherwise (a view of unknown side, 0, counts with either side)."""
    if not all(any(vs == s for vs in sides) for s in (1, -1)):
        return list(range(len(values)))
    groups = [[i for i, vs in enumerate(sides) if vs in (s, 0)] for s in (1, -1)]
    return max(groups, key=lambda g: float(np.mean([values[i] for i in g])))
