"""Per-frame tree ground truth: boxes from mesh vertices, view flags, occlusion, YOLO labels."""
import math

import numpy as np
import pytest

from camera_scenes import ground, look_from, merge, tree, tree_truth, wall_x, world_of
from orchard_sim import camera_model as cm
from orchard_sim.frame_truth import TreeVertexIndex, tree_boxes, yolo_label
from orchard_sim.lighting import Lighting
from orchard_sim.renderer import Renderer

INTR = cm.PinholeCamera.from_fov(320, 180, 87.0, 58.0)
CAMERA = look_from(0.0, 0.0, 0.8)          # 0.8 m above the ground, looking east (+x)


def _scene(trees, extra=()):
    mesh = merge(ground(), wall_x(25.0, -40, 40, 0, 10), *[tree(*t) for t in trees], *extra)
    return world_of([tree_truth(*t) for t in trees]), mesh


def _boxes(world, mesh, T=CAMERA, intr=INTR):
    view = Renderer(mesh, Lighting()).render(T, intr, want_color=False)
    return {b.tree_id: b for b in tree_boxes(world, mesh, T, intr, view, 3.0)}, view


def _pixel_bounds(view, tree_id):
    rows, cols = np.nonzero(view.owner == tree_id)
    return cols.min(), rows.min(), cols.max() + 1, rows.max() + 1     # pixel-edge coordinates


def test_box_matches_the_rendered_pixels_of_an_unoccluded_tree():
    small = (3, 2.2, 0.0, 1.6, 0.05, 0.4)                # id, x, y, height, trunk r, crown r
    world, mesh = _scene([small])
    boxes, view = _boxes(world, mesh)
    b = boxes[3]
    x0, y0, x1, y1 = _pixel_bounds(view, 3)
    assert abs(b.x_min - x0) <= 2 and abs(b.x_max - x1) <= 2
    assert abs(b.y_min - y0) <= 2 and abs(b.y_max - y1) <= 2
    assert b.fully_in_view and b.in_depth_range
    assert b.visible_fraction == pytest.approx(1.0, abs=0.02)
    assert b.distance == pytest.approx(2.2) and b.height == 1.6
    assert b.pixel_count == (view.owner == 3).sum() > 100
    # The box encloses the tree top, 0.8 m above the camera at 2.2 m (the crown's near side,
    # closer to the camera, projects a little higher).
    top = INTR.cy + 0.5 - INTR.fy * 0.8 / 2.2
    assert top - 2.0 < b.y_min <= top


def test_partially_out_of_view_is_not_fully_in_view():
    world, mesh = _scene([(1, 2.2, 1.9, 1.6, 0.05, 0.4)])  # +y is left in the image
    boxes, view = _boxes(world, mesh)
    b = boxes[1]
    assert b.x_min == 0.0 and b.x_max > 5 and not b.fully_in_view
    assert (view.owner[:, 0] == 1).any()                  # it is cut by the left image edge


def test_tree_farther_than_3m_is_not_in_depth_range():
    world, mesh = _scene([(2, 5.0, 0.0, 2.5, 0.06, 0.6)])
    b = _boxes(world, mesh)[0][2]
    assert b.fully_in_view and not b.in_depth_range
    world, mesh = _scene([(2, 2.2, 0.0, 1.6, 0.05, 0.4)])
    assert _boxes(world, mesh)[0][2].in_depth_range


def test_visible_fraction_drops_behind_a_wall():
    t = (4, 2.4, 0.0, 1.6, 0.05, 0.4)
    clear = _boxes(*_scene([t]))[0][4].visible_fraction
    half = _boxes(*_scene([t], [wall_x(1.5, -3, 3, 0.0, 0.8)]))[0][4]      # hides the lower half
    hidden = _boxes(*_scene([t], [wall_x(1.5, -3, 3, 0.0, 3.0)]))[0][4]    # hides all of it
    assert clear > 0.98
    assert 0.2 < half.visible_fraction < 0.8
    assert hidden.visible_fraction < 0.02 and hidden.pixel_count == 0
    # The box does not change: it encloses the whole tree whether seen or not.
    assert half.x_min == pytest.approx(_boxes(*_scene([t]))[0][4].x_min)


def test_trees_behind_or_beside_the_camera_are_not_listed_and_others_are():
    world, mesh = _scene([(0, -3.0, 0.0, 2.0), (1, 0.0, 6.0, 2.0), (2, 4.0, 0.5, 2.0)])
    boxes, _ = _boxes(world, mesh)
    assert sorted(boxes) == [2]
    # Looking straight down from 6 m above tree 2: only it is in view, whole, beyond 3 m.
    boxes, _ = _boxes(world, mesh, look_from(4.0, 0.5, 6.0, pitch=math.pi / 2))
    assert sorted(boxes) == [2]
    assert boxes[2].fully_in_view and not boxes[2].in_depth_range
    assert boxes[2].distance == pytest.approx(0.0, abs=1e-9)


def test_index_can_be_reused_and_ignores_non_tree_vertices():
    world, mesh = _scene([(5, 2.2, 0.0, 1.6, 0.05, 0.4)])
    index = TreeVertexIndex(mesh)
    assert list(index.slices) == [5]
    assert len(index.vertices) == (mesh.vertex_owner == 5).sum()
    view = Renderer(mesh, Lighting()).render(CAMERA, INTR, want_color=False)
    a = tree_boxes(world, mesh, CAMERA, INTR, view, 3.0, index=index)
    b = tree_boxes(world, mesh, CAMERA, INTR, view, 3.0)
    assert a == b
    with pytest.raises(ValueError):
        tree_boxes(world, mesh, CAMERA, cm.PinholeCamera.from_fov(64, 36, 87, 58), view, 3.0)


def test_yolo_label_is_normalised_centre_and_size():
    world, mesh = _scene([(3, 2.2, 0.0, 1.6, 0.05, 0.4)])
    b = _boxes(world, mesh)[0][3]
    cx, cy, w, h = yolo_label(b, INTR)
    assert cx == pytest.approx((b.x_min + b.x_max) / 2 / 320) and w == pytest.approx((b.x_max - b.x_min) / 320)
    assert cy == pytest.approx((b.y_min + b.y_max) / 2 / 180) and h == pytest.approx((b.y_max - b.y_min) / 180)
    assert 0 < w <= 1 and 0 < h <= 1 and cx == pytest.approx(0.5, abs=0.02)


def test_default_world_boxes_enclose_every_rendered_tree_pixel():
    orchard = pytest.importorskip("orchard_sim.orchard")
    mesh_mod = pytest.importorskip("orchard_sim.mesh")
    if not hasattr(orchard, "generate_world") or not hasattr(mesh_mod, "build_mesh"):
        pytest.skip("orchard.generate_world / mesh.build_mesh not written yet")
    world = orchard.generate_world()
    mesh = mesh_mod.build_mesh(world)
    cfg = cm.CameraConfig()
    intr = cm.PinholeCamera.from_fov(424, 240, 69.0, 42.0)
    tree0 = world.trees[0]
    T = cm.T_map_optical(tree0.x + 1.0, tree0.y + 2.0, 1.5, -math.pi / 2, 0.1, cfg, stream="color")
    view = Renderer(mesh, Lighting()).render(T, intr, want_color=False)
    boxes = tree_boxes(world, mesh, T, intr, view, cfg.depth_max)
    assert len(boxes) >= 2
    seen = {int(i) for i in np.unique(view.owner) if i >= 0}
    assert seen <= {b.tree_id for b in boxes}
    for b in boxes:
        if b.pixel_count:
            x0, y0, x1, y1 = _pixel_bounds(view, b.tree_id)
            assert b.x_min - 1 <= x0 and x1 <= b.x_max + 1 and b.y_min - 1 <= y0 and y1 <= b.y_max + 1
        assert 0 <= b.x_min < b.x_max <= intr.width and 0 <= b.y_min < b.y_max <= intr.height
        assert 0.0 <= b.visible_fraction <= 1.0
