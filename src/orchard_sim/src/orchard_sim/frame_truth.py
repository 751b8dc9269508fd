"""Per-frame ground truth of the orchard trees a camera sees: 2D boxes and visibility.

The paper labelled boxes that enclose the whole tree including minor branches (sec. 5), so a
tree's box is the bound of the projection of all of its mesh vertices (for a triangle mesh the
projected extremes are vertices), clipped to the image. Boxes are in pixel-edge coordinates:
the image spans x in [0, W], y in [0, H], so pixel (col, row) covers [col, col + 1) x
[row, row + 1) and a projected point u (pixel-centre convention of camera_model) lies at x = u + 0.5.
Use the colour optical frame, colour intrinsics and the colour View for YOLO labels, the depth
ones for point-cloud evaluation.
"""
from dataclasses import dataclass
from typing import List

import numpy as np

_FRONT_Z = 1e-3          # m: vertices closer to the image plane than this count as behind
_OCCLUSION_TOL = 0.05    # m: a vertex this far behind the first hit at its pixel is still visible


@dataclass
class TreeBox:
    tree_id: int
    x_min: float              # px, pixel-edge coordinates, clipped to [0, W] x [0, H]
    y_min: float
    x_max: float
    y_max: float
    fully_in_view: bool       # whole tree in front of the camera and its box inside the image
    in_depth_range: bool      # every vertex within (0, depth_max] along the optical axis
    visible_fraction: float   # in-image vertices not hidden by other objects, in [0, 1]
    distance: float           # horizontal camera-to-stem distance (m)
    height: float             # true tree height (m)
    pixel_count: int = 0      # pixels of the View whose first hit is this tree


class TreeVertexIndex:
    """Vertex indices of every tree in a mesh, grouped once (reuse it across frames)."""

    def __init__(self, mesh):
        owner = np.asarray(mesh.vertex_owner)
        trees = np.flatnonzero(owner >= 0)
        order = trees[np.argsort(owner[trees], kind="stable")]
        ids, starts = np.unique(owner[order], return_index=True)
        ends = np.append(starts[1:], len(order))
        self.vertices = np.asarray(mesh.vertices, dtype=np.float64)[order]
        self.slices = {int(i): slice(int(s), int(e)) for i, s, e in zip(ids, starts, ends)}


def tree_boxes(world, mesh, T_map_optical, intr, view, depth_max, index=None, lens=None) -> List[TreeBox]:
    """TreeBox of every tree of ``world`` whose projection touches the image.

    view: the renderer.View of this pose and intrinsics (for occlusion); index: a TreeVertexIndex
    of ``mesh`` (built here when None); lens: the LensDistortion of raw images (boxes in raw
    pixels), None for pinhole images.
    """
    if index is None:
        index = TreeVertexIndex(mesh)
    T = np.asarray(T_map_optical, dtype=np.float64)
    R, o = T[:3, :3], T[:3, 3]
    p = (index.vertices - o) @ R                      # all tree vertices in the optical frame
    w, h = intr.width, intr.height
    if view.z.shape != (h, w):
        raise ValueError("view %s does not match intrinsics %dx%d" % (view.z.shape, w, h))
    pixel_counts = _pixel_counts(view.owner)

    boxes = []
    for tree in world.trees:
        sl = index.slices.get(tree.id)
        if sl is None:
            continue
        q = p[sl]
        z = q[:, 2]
        front = z > _FRONT_Z
        if not front.any():
            continue
        x = intr.fx * q[front, 0] / z[front] + intr.cx + 0.5
        y = intr.fy * q[front, 1] / z[front] + intr.cy + 0.5
        bx, by = (x, y) if lens is None else lens.pixels(x, y)
        bx0, bx1, by0, by1 = bx.min(), bx.max(), by.min(), by.max()
        if bx1 <= 0 or by1 <= 0 or bx0 >= w or by0 >= h:
            continue
        inside = (x >= 0) & (x < w) & (y >= 0) & (y < h)
        boxes.append(TreeBox(
            tree_id=int(tree.id),
            x_min=float(max(bx0, 0.0)), y_min=float(max(by0, 0.0)),
            x_max=float(min(bx1, w)), y_max=float(min(by1, h)),
            fully_in_view=bool(front.all() and bx0 >= 0 and by0 >= 0 and bx1 <= w and by1 <= h),
            in_depth_range=bool(front.all() and (z <= depth_max).all()),
            visible_fraction=_visible_fraction(x[inside], y[inside], z[front][inside], tree.id, view),
            distance=float(np.hypot(tree.x - o[0], tree.y - o[1])),
            height=float(tree.height),
            pixel_count=int(pixel_counts.get(int(tree.id), 0))))
    return boxes


def _visible_fraction(x, y, z, tree_id, view):
    if len(z) == 0:
        return 0.0
    col = np.minimum(x.astype(np.int64), view.z.shape[1] - 1)
    row = np.minimum(y.astype(np.int64), view.z.shape[0] - 1)
    # Why also "owner is the tree": the tree's own front hides its back vertices, which is not
    # occlusion by something else (an unoccluded tree scores 1).
    seen = (z <= view.z[row, col] + _OCCLUSION_TOL) | (view.owner[row, col] == tree_id)
    return float(seen.mean())


def _pixel_counts(owner):
    ids = owner[owner >= 0]
    if ids.size == 0:
        return {}
    counts = np.bincount(ids.ravel())
    nz = np.flatnonzero(counts)
    return dict(zip(nz.tolist(), counts[nz].tolist()))


def yolo_label(box, intr):
    """YOLO (cx, cy, w, h), normalised by the image size, of a TreeBox."""
    return ((box.x_min + box.x_max) / 2.0 / intr.width, (box.y_min + box.y_max) / 2.0 / intr.height,
            (box.x_max - box.x_min) / intr.width, (box.y_max - box.y_min) / intr.height)
