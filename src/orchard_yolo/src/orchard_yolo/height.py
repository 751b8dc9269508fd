"""Tree height and distance from a detection box (the paper's section 8.1; ROS-free).

Two estimates per box, both reported:

* **paper**: height = box pixel height x distance / focal length (fy), the pinhole relation the
  paper uses, with the distance from the drone to the tree taken "from the drone position and
  estimated tree position": the mapped tree (``/trees/map``) whose stem projects into the box,
  nearest to the box's centre column; its depth along the optical axis is the distance. Without a
  map the distance comes from the aligned depth below. With a map, a box that no mapped stem
  projects into has no height (``map_match_required``): it holds part of a tree whose stem is out of
  the image (a crown cut by the image side) or no tree, and its depth is a crown's near side.
* **depth**: the same relation with the distance = median of the valid aligned depth inside the
  box's stem region (a central strip of the box's lower part, ``HeightConfig.stem_*``). When a
  mapped tree matched the box, a stem depth farther than ``depth_map_agreement`` from the mapped
  stem's is not this tree's (a tree of the row behind, beyond the depth range, seen through a gap:
  the strip holds the near row's crowns) and the depth estimate is NaN.

The crown width follows from the box width and fx the same way (NaN for a box cut at the left or
right border).

A box that touches the top or bottom image border does not hold the whole tree: its heights are
NaN when ``require_full_box`` (the paper measured trees seen whole). Nor does a box whose tree goes
on above it (``continues_above``): a trunk seen close, boxed below the image's top edge, with the
rest of the stem in the depth image above the box at the stem's own depth; a whole tree has sky or a
farther row there.
"""
import math
from dataclasses import asdict, dataclass

import numpy as np
from orchard_plumbing.params import ConfigError, dataclass_from_dict

NAN = float("nan")


class HeightConfigError(ValueError):
    pass


@dataclass
class HeightConfig:
    """Stem region and validity rules (fractions of the box: 0 = left / top edge, 1 = right / bottom)."""
    stem_x_min: float = 0.40         # stem strip, fraction of the box width from its left edge
    stem_x_max: float = 0.60
    stem_y_min: float = 0.60         # stem strip, fraction of the box height from its top edge
    stem_y_max: float = 0.95
    min_depth_pixels: int = 10       # valid depth pixels needed in the stem region
    depth_min: float = 0.1           # m, nearer depth is invalid (D435i min range ~0.1 m)
    depth_max: float = 10.0          # m, farther depth is invalid
    require_full_box: bool = True    # NaN height for a box touching the top / bottom image border
    border_px: float = 2.0           # px: "touching" the border
    map_match_margin: float = 0.1    # fraction of the box width a mapped stem may lie outside the box
    map_match_depth_band: float = 1.0  # m: only stems this close to the nearest one in the box column
    #                                  (the visible row; rows behind project into the same column)
    map_match_required: bool = True    # with a map, NaN heights for a box no mapped stem projects into
    depth_map_agreement: float = 0.5   # m: stem depth vs the matched mapped stem's depth; farther: not
    #                                  this tree's depth, NaN (0: no check)
    above_gap: float = 0.10          # fraction of the box height between its top and the band above it
    above_band: float = 0.15         # fraction of the box height: the band above the box (0: no check)
    above_agreement: float = 0.3     # m: band depth this close to the stem's is the same tree
    above_fraction: float = 0.3      # share of the band's valid pixels at the stem's depth: the tree goes on

    def validate(self):
        if not 0 <= self.stem_x_min < self.stem_x_max <= 1 or not 0 <= self.stem_y_min < self.stem_y_max <= 1:
            raise HeightConfigError("stem_x_min < stem_x_max and stem_y_min < stem_y_max, all in [0, 1], needed "
                                    "(got x %s..%s, y %s..%s)" % (self.stem_x_min, self.stem_x_max,
                                                                  self.stem_y_min, self.stem_y_max))
        if self.min_depth_pixels < 1:
            raise HeightConfigError("min_depth_pixels = %r: must be >= 1" % self.min_depth_pixels)
        if not 0 <= self.depth_min < self.depth_max:
            raise HeightConfigError("depth_min < depth_max needed (%r, %r)" % (self.depth_min, self.depth_max))
        if self.border_px < 0 or self.map_match_margin < 0 or self.map_match_depth_band < 0 \
                or not self.depth_map_agreement >= 0:
            raise HeightConfigError("border_px, map_match_margin, map_match_depth_band and depth_map_agreement "
                                    "must be >= 0")
        if not (self.above_gap >= 0 and self.above_band >= 0 and self.above_agreement > 0
                and 0 < self.above_fraction <= 1):
            raise HeightConfigError("above_gap, above_band >= 0, above_agreement > 0 and above_fraction in (0, 1] "
                                    "needed (got %r, %r, %r, %r)" % (self.above_gap, self.above_band,
                                                                     self.above_agreement, self.above_fraction))
        return self

    @classmethod
    def from_dict(cls, d):
        try:
            return dataclass_from_dict(cls, d, prefix="height/").validate()
        except ConfigError as exc:       # an unknown key, named with the known ones
            raise HeightConfigError(str(exc)) from exc

    def to_dict(self):
        return asdict(self)


@dataclass
class BoxHeight:
    """What the node publishes for one box."""
    height_paper: float      # m (NaN when unknown)
    distance_paper: float    # m along the optical axis (map or depth)
    distance_source: str     # "map" | "depth" | "none"
    height_depth: float      # m
    distance_depth: float    # m (median stem depth)
    tree_id: int             # mapped tree the box was associated with, -1 if none
    position: tuple          # (x, y, z) of the box centre at distance_paper, camera optical frame (NaN unknown)
    full_box: bool           # the box does not touch the top / bottom border, nor does its tree go on above it
    width_paper: float = NAN  # m, crown width = box pixel width x distance / fx (NaN when cut at the left / right)
    width_depth: float = NAN


def pinhole_height(box_h_px, distance, fy):
    """The paper's relation: height = pixel height x distance / focal length."""
    if not (distance > 0 and fy > 0) or not math.isfinite(distance):
        return NAN
    return float(box_h_px) * float(distance) / float(fy)


def stem_region(box, cfg, width, height):
    """(x0, y0, x1, y1) integer pixel window of the box's stem strip, clipped to the image."""
    x1, y1, x2, y2 = (float(v) for v in box[:4])
    bw, bh = x2 - x1, y2 - y1
    xa = int(math.floor(x1 + cfg.stem_x_min * bw))
    xb = int(math.ceil(x1 + cfg.stem_x_max * bw))
    ya = int(math.floor(y1 + cfg.stem_y_min * bh))
    yb = int(math.ceil(y1 + cfg.stem_y_max * bh))
    xa, xb = max(0, min(xa, width)), max(0, min(max(xb, xa + 1), width))
    ya, yb = max(0, min(ya, height)), max(0, min(max(yb, ya + 1), height))
    return xa, ya, xb, yb


def stem_depth(depth_m, box, cfg):
    """Median valid depth (m) in the stem region of a box, NaN with fewer than min_depth_pixels."""
    if depth_m is None:
        return NAN
    h, w = depth_m.shape[:2]
    xa, ya, xb, yb = stem_region(box, cfg, w, h)
    patch = depth_m[ya:yb, xa:xb]
    valid = patch[np.isfinite(patch) & (patch > cfg.depth_min) & (patch < cfg.depth_max)]
    if valid.size < cfg.min_depth_pixels:
        return NAN
    return float(np.median(valid))


def continues_above(depth_m, box, distance, cfg):
    """True when the depth above the box (a band of its stem columns, above_gap x the box height
    above its top) is mostly at the stem's distance: the tree goes on above the box, which holds
    only its lower part. A box whose top is nearer the image's top than the gap is checked on the
    upper half of the rows above it (a trunk seen close fills the image's height, boxed a few rows
    short of its top; a whole tree boxed a few rows into its crown has sky there). False without
    depth, distance or enough valid pixels to tell."""
    if depth_m is None or cfg.above_band <= 0 or not math.isfinite(distance):
        return False
    h, w = depth_m.shape[:2]
    top = float(box[1])
    bh = float(box[3] - box[1])
    yb = int(math.floor(top - cfg.above_gap * bh))
    ya = int(math.floor(top - (cfg.above_gap + cfg.above_band) * bh))
    if yb <= 0:                       # the gap reaches past the image's top: the rows next to it
        ya, yb = 0, int(math.floor(0.5 * top))
    ya, yb = max(0, ya), min(h, yb)
    if yb <= ya:
        return False
    xa, _, xb, _ = stem_region(box, cfg, w, h)
    patch = depth_m[ya:yb, xa:xb]
    valid = patch[np.isfinite(patch) & (patch > cfg.depth_min) & (patch < cfg.depth_max)]
    if valid.size < cfg.min_depth_pixels:
        return False
    same = np.count_nonzero(np.abs(valid - distance) <= cfg.above_agreement)
    return same >= cfg.min_depth_pixels and same >= cfg.above_fraction * valid.size


def scale_depth_to_image(depth_m, width, height):
    """Aligned depth of another resolution resampled (nearest) to the colour image size."""
    if depth_m is None or depth_m.shape[:2] == (height, width):
        return depth_m
    import cv2
    return cv2.resize(depth_m, (width, height), interpolation=cv2.INTER_NEAREST)


def match_mapped_tree(box, intr, T_camera_map, tree_ids, tree_positions, margin, depth_band=1.0):
    """(tree id, depth along the optical axis) of the mapped tree whose stem projects into the box
    column, nearest to the box centre among the stems of the nearest row in that column (within
    depth_band m of the nearest stem: the trees of rows behind, seen through the lane, project into
    the same column but are hidden by the box's tree); (-1, NaN) when none does.

    T_camera_map: 4x4 transform of map points into the camera optical frame; tree_positions (N, 3)
    stem positions in the map frame."""
    if T_camera_map is None or tree_positions is None or not len(tree_positions):
        return -1, NAN
    P = np.asarray(tree_positions, dtype=np.float64).reshape(-1, 3)
    T = np.asarray(T_camera_map, dtype=np.float64)
    pc = P @ T[:3, :3].T + T[:3, 3]
    z = pc[:, 2]
    front = z > 0.05
    if not np.any(front):
        return -1, NAN
    # Boxes are in pixel-edge coordinates (TreeDetection.msg): the stems' columns too.
    u = np.where(front, intr.project_edges(np.where(front[:, None], pc, 1.0))[0][:, 0], np.nan)
    x1, x2 = float(box[0]), float(box[2])
    m = margin * (x2 - x1)
    inside = front & (u >= x1 - m) & (u <= x2 + m)
    if not np.any(inside):
        return -1, NAN
    centre = 0.5 * (x1 + x2)
    cand = np.nonzero(inside)[0]
    cand = cand[z[cand] <= z[cand].min() + depth_band]
    k = cand[np.argmin(np.abs(u[cand] - centre) + 1e-6 * z[cand])]
    return int(tree_ids[k]), float(z[k])


def _distances(box, intr, cfg, depth_m, T_camera_map, tree_ids, tree_positions):
    """(tree id, stem depth, (paper distance, its source)) of a box: the mapped stem's depth when one
    matched, else the stem strip's; the strip's is NaN when it disagrees with the mapped stem's."""
    d_depth = stem_depth(depth_m, box, cfg)
    tid, d_map = -1, NAN
    if intr is not None:
        tid, d_map = match_mapped_tree(box, intr, T_camera_map, tree_ids, tree_positions, cfg.map_match_margin,
                                       cfg.map_match_depth_band)
    if math.isfinite(d_map) and math.isfinite(d_depth) and cfg.depth_map_agreement > 0 \
            and abs(d_depth - d_map) > cfg.depth_map_agreement:
        d_depth = NAN          # the strip sees what stands in front of (or behind) the mapped stem
    if math.isfinite(d_map):
        return tid, d_depth, (d_map, "map")
    if math.isfinite(d_depth):
        return tid, d_depth, (d_depth, "depth")
    return tid, d_depth, (NAN, "none")


def _whole(box, intr, cfg, depth_m, distance):
    """(whole in height, whole in width): the box touches no border (and, in height, its tree does
    not go on above it)."""
    if intr is None or not cfg.require_full_box:
        return True, True
    full = box[1] > cfg.border_px and box[3] < intr.height - cfg.border_px \
        and not continues_above(depth_m, box, distance, cfg)
    return full, box[0] > cfg.border_px and box[2] < intr.width - cfg.border_px


def box_heights(box, intr, cfg, depth_m=None, T_camera_map=None, tree_ids=None, tree_positions=None):
    """BoxHeight of one detection box (x1, y1, x2, y2 in colour image pixels).

    intr None (no camera_info yet): every height and position NaN. depth_m: aligned depth in m
    at the colour resolution (NaN / 0 invalid) or None."""
    tid, d_depth, (d_paper, source) = _distances(box, intr, cfg, depth_m, T_camera_map, tree_ids, tree_positions)
    if intr is None:
        return BoxHeight(NAN, d_paper, source, NAN, d_depth, tid, (NAN, NAN, NAN), True)
    full, full_w = _whole(box, intr, cfg, depth_m, d_depth if math.isfinite(d_depth) else d_paper)
    # a mapped orchard, yet no stem in this box: not a whole tree
    unmatched = cfg.map_match_required and tid < 0 and T_camera_map is not None and tree_positions is not None \
        and len(tree_positions) > 0
    box_h, box_w = float(box[3] - box[1]), float(box[2] - box[0])
    tall, wide = full and not unmatched, full_w and not unmatched
    hp = pinhole_height(box_h, d_paper, intr.fy) if tall else NAN
    hd = pinhole_height(box_h, d_depth, intr.fy) if tall else NAN
    if math.isfinite(d_paper):
        uc, vc = 0.5 * (box[0] + box[2]), 0.5 * (box[1] + box[3])
        pos = ((uc - intr.cx) * d_paper / intr.fx, (vc - intr.cy) * d_paper / intr.fy, d_paper)
    else:
        pos = (NAN, NAN, NAN)
    wp = pinhole_height(box_w, d_paper, intr.fx) if wide else NAN
    wd = pinhole_height(box_w, d_depth, intr.fx) if wide else NAN
    return BoxHeight(hp, d_paper, source, hd, d_depth, tid, tuple(float(v) for v in pos), full, wp, wd)
