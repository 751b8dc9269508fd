"""Height from a box: the paper's pinhole relation with the map distance, and the stem depth."""
import math

import numpy as np
from orchard_plumbing.camera import PinholeCamera
import pytest

from orchard_yolo.height import (HeightConfig, HeightConfigError, box_heights, match_mapped_tree,
                                 pinhole_height, stem_depth, stem_region)

INTR = PinholeCamera(640, 480, 500.0, 500.0, 320.0, 240.0)
# camera optical frame = map rotated: map x forward -> optical z, map y left -> optical -x, map z up -> -y
R = np.array([[0, -1, 0], [0, 0, -1], [1, 0, 0]], dtype=float)
T_CAM_MAP = np.eye(4)
T_CAM_MAP[:3, :3] = R
T_CAM_MAP[:3, 3] = R @ -np.array([0.0, 0.0, 1.5])     # camera 1.5 m above the map origin


def test_pinhole_height():
    assert pinhole_height(200, 2.5, 500) == pytest.approx(1.0)
    assert math.isnan(pinhole_height(200, float("nan"), 500))
    assert math.isnan(pinhole_height(200, 2.0, 0))


def test_stem_region_and_depth_median():
    cfg = HeightConfig()
    box = (100, 50, 200, 450)
    assert stem_region(box, cfg, 640, 480) == (140, 290, 160, 430)
    depth = np.full((480, 640), 9.0, np.float32)
    depth[290:430, 140:160] = 2.0
    depth[290:300, 140:160] = np.nan            # holes are ignored
    assert stem_depth(depth, box, cfg) == pytest.approx(2.0)
    depth[:] = np.nan
    assert math.isnan(stem_depth(depth, box, cfg))
    with pytest.raises(HeightConfigError, match="stem_x_min"):
        HeightConfig(stem_x_min=0.7, stem_x_max=0.6).validate()


def test_mapped_tree_matching():
    ids = np.array([7, 8, 9])
    trees = np.array([[3.0, 0.0, 0.0], [3.0, -1.0, 0.0], [-2.0, 0.0, 0.0]])   # 9 is behind the camera
    # tree 7 straight ahead at 3 m projects to u = 320; tree 8 (1 m right) to u = 320 + 500 / 3
    tid, z = match_mapped_tree((250, 10, 390, 470), INTR, T_CAM_MAP, ids, trees, 0.1)
    assert (tid, z) == (7, pytest.approx(3.0))
    tid, z = match_mapped_tree((440, 10, 520, 470), INTR, T_CAM_MAP, ids, trees, 0.1)
    assert (tid, z) == (8, pytest.approx(3.0))
    assert match_mapped_tree((0, 0, 50, 50), INTR, T_CAM_MAP, ids, trees, 0.1)[0] == -1


def test_a_tree_of_a_row_behind_in_the_same_column_is_not_matched():
    """Through the lane the trees of the rows behind project into the box's column; the box shows
    the nearest row's tree, even when a stem behind projects nearer the box centre."""
    ids = np.array([7, 8])
    trees = np.array([[2.3, 0.2, 0.0], [10.3, 0.0, 0.0]])   # 7 at 2.3 m, 0.2 m left; 8 two rows behind
    tid, z = match_mapped_tree((250, 10, 390, 470), INTR, T_CAM_MAP, ids, trees, 0.1)
    assert (tid, z) == (7, pytest.approx(2.3))
    tid, z = match_mapped_tree((250, 10, 390, 470), INTR, T_CAM_MAP, ids, trees, 0.1, depth_band=100.0)
    assert tid == 8       # without the band, the stem nearest the box centre would win


def test_box_heights_map_then_depth_fallback():
    cfg = HeightConfig()
    ids, trees = np.array([7]), np.array([[3.0, 0.0, 0.0]])
    box = (250, 40, 390, 440)                        # 400 px tall, inside the image
    depth = np.full((480, 640), 2.9, np.float32)
    depth[:40] = np.nan                              # sky above the tree
    b = box_heights(box, INTR, cfg, depth, T_CAM_MAP, ids, trees)
    assert b.distance_source == "map" and b.tree_id == 7
    assert b.height_paper == pytest.approx(400 * 3.0 / 500)         # 2.4 m
    assert b.height_depth == pytest.approx(400 * 2.9 / 500)
    assert b.width_paper == pytest.approx(140 * 3.0 / 500)
    assert b.position[2] == pytest.approx(3.0) and b.position[0] == pytest.approx(0.0)
    b = box_heights(box, INTR, cfg, depth)          # no map: the paper's height uses the depth distance
    assert b.distance_source == "depth" and b.tree_id == -1
    assert b.height_paper == pytest.approx(b.height_depth)
    b = box_heights(box, INTR, cfg)                 # neither
    assert b.distance_source == "none" and math.isnan(b.height_paper) and math.isnan(b.height_depth)
    b = box_heights((250, 0, 390, 440), INTR, cfg, depth)   # touches the top border: not the whole tree
    assert math.isnan(b.height_paper) and not b.full_box
    b = box_heights(box, None, cfg, depth)          # no camera_info
    assert math.isnan(b.height_paper) and b.distance_depth == pytest.approx(2.9)


def test_with_a_map_a_box_no_mapped_stem_projects_into_has_no_height():
    """A crown cut by the image side, its stem out of the image: no whole tree, no height; the box
    is still located (by its depth) and the check can be turned off."""
    cfg = HeightConfig()
    ids, trees = np.array([7]), np.array([[3.0, 0.0, 0.0]])     # projects to the image centre
    side_box = (560, 170, 638, 460)
    depth = np.full((480, 640), 2.6, np.float32)
    depth[:170] = np.nan                                     # sky above the crown
    b = box_heights(side_box, INTR, cfg, depth, T_CAM_MAP, ids, trees)
    assert b.tree_id == -1 and b.distance_source == "depth"
    assert math.isnan(b.height_paper) and math.isnan(b.height_depth) and math.isnan(b.width_paper)
    assert b.position[2] == pytest.approx(2.6)
    b = box_heights(side_box, INTR, HeightConfig(map_match_required=False), depth, T_CAM_MAP, ids, trees)
    assert b.height_paper == pytest.approx(290 * 2.6 / 500)
    b = box_heights(side_box, INTR, cfg, depth)                # no map at all: the depth distance serves
    assert b.height_paper == pytest.approx(290 * 2.6 / 500)


def test_a_stem_depth_that_is_not_the_mapped_trees_gives_no_depth_height():
    """A tree of the row behind seen through a gap: the stem strip holds the near row (2.3 m), the
    mapped stem is at 6.7 m. The paper's height stands; the depth one is NaN, not 0.34 x short."""
    cfg = HeightConfig()
    ids, trees = np.array([10]), np.array([[6.7, 0.0, 0.0]])
    box = (250, 140, 390, 340)
    near_row = np.full((480, 640), 2.3, np.float32)
    near_row[:140] = np.nan                                  # sky above the crowns
    b = box_heights(box, INTR, cfg, near_row, T_CAM_MAP, ids, trees)
    assert b.tree_id == 10 and b.height_paper == pytest.approx(200 * 6.7 / 500)
    assert math.isnan(b.distance_depth) and math.isnan(b.height_depth) and math.isnan(b.width_depth)
    b = box_heights(box, INTR, HeightConfig(depth_map_agreement=0.0), near_row, T_CAM_MAP, ids, trees)
    assert b.height_depth == pytest.approx(200 * 2.3 / 500)     # the check off: the old answer
    own = np.full((480, 640), 6.5, np.float32)
    own[:140] = np.nan
    b = box_heights(box, INTR, cfg, own, T_CAM_MAP, ids, trees)
    assert b.height_depth == pytest.approx(200 * 6.5 / 500)     # within 0.5 m: the tree's own depth
    with pytest.raises(HeightConfigError, match="depth_map_agreement"):
        HeightConfig(depth_map_agreement=-1.0).validate()


def test_a_trunk_boxed_below_the_image_top_with_the_stem_going_on_above_has_no_height():
    """A trunk seen close: the box ends below the image's top, the stem goes on above it at the
    same depth. The box holds part of the tree, not the tree; a whole tree has sky above it."""
    cfg = HeightConfig()
    box = (300, 200, 340, 470)                      # a 40 px trunk box, top at row 200
    depth = np.full((480, 640), np.nan, np.float32)  # sky: no depth
    depth[:, 300:340] = 1.2                         # the stem, from the image top down
    trunk = box_heights(box, INTR, cfg, depth)
    assert not trunk.full_box
    assert math.isnan(trunk.height_paper) and math.isnan(trunk.height_depth)
    assert trunk.distance_depth == pytest.approx(1.2)     # the distance is still given
    depth[:190, :] = np.nan                         # the same stem ending at the box's top
    whole = box_heights(box, INTR, cfg, depth)
    assert whole.full_box and whole.height_depth == pytest.approx(270 * 1.2 / 500)
    depth[:190, :] = 6.0                            # a farther row above the box: still the whole tree
    assert box_heights(box, INTR, cfg, depth).full_box
    depth[:190, :] = np.nan
    depth[150:190, 318:322] = 1.25                  # a twig above the crown: 4 of the band's 8 columns
    assert box_heights(box, INTR, cfg, depth).full_box is False   # half the band's columns: it goes on
    depth[150:190, 318:322] = np.nan
    depth[150:151, 316:324] = 1.25                  # 8 pixels only: not enough to tell
    assert box_heights(box, INTR, cfg, depth).full_box
    near_top = (300, 12, 340, 470)                  # boxed 12 rows short of the image top, the stem above
    depth[:, 300:340] = 1.2
    assert not box_heights(near_top, INTR, cfg, depth).full_box
    depth[:8, :] = np.nan                           # sky at the border, the crown's top rows above the box:
    assert box_heights(near_top, INTR, cfg, depth).full_box  # a whole tree boxed 4 rows short of its top
    off = HeightConfig(above_band=0.0)              # the check off
    depth[:, 300:340] = 1.2
    assert box_heights(box, INTR, off, depth).full_box
    with pytest.raises(HeightConfigError, match="above_fraction"):
        HeightConfig(above_fraction=0.0).validate()
