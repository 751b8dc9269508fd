"""The paper's section 8 detection scoring, frame by frame against the simulator's per-frame truth
(orchard_msgs/FrameTruth on /sim/ground_truth/frame).

Full tree (sec. 8.1 "a full tree visible in the input"), per method, in the view that method sees:

- YOLO (colour image): ``fully_in_view`` (its unclipped box lies inside the colour image) and at
  least ``min_visible`` of it not hidden (``visible_fraction``), ``is_full_tree``. Not
  ``in_depth_range``: an RGB detector sees the far side of a crown beyond 3 m just as well (its
  height uses the mapped distance to the stem, sec. 8.1). Used for YOLO's table 2.
- PCP and the fused detector (depth camera, the ROI crop of its cloud): FrameTruth describes the
  colour camera (69 x 42 deg, narrower than the depth camera's 87 x 58 and than PCP's 50 x 52 deg
  ROI) and its ``in_depth_range`` wants every point, the far side of the crown included, within
  3 m, which a horizontal view at 2-3 m never gives; so the true tree (stem, height and crown
  width of /sim/ground_truth/trees) is put into the depth optical frame with the cloud's pose at
  its stamp (``depth_full_trees``): its envelope - stem base and top on the tree axis, the crown's
  two lateral extremes (+- crown_width / 2 across the line of sight, at mid height) and its near
  side - must lie inside orchard_pcp's ROI frustum at least ``roi_boundary_margin`` from its
  planes (closer and the pipeline rejects the cluster as partial, sec. 6), the near side beyond
  ``roi_z_min``, the axis (where base and top are) within ``depth_max`` (sec. 9: the crown's far
  side may lie beyond, hidden anyway), and at least ``min_visible`` of the tree not hidden in the
  colour frame (the two optical centres are 1.5 cm apart; a tree with no box there is not full).
  Without the cloud's pose the colour rule with ``in_depth_range`` and the ROI image window below
  are used instead.

Clusters (PCP and the fused detector): FrameTruth has no per-pixel owner, so "a cluster holding
one full tree" is judged in the map: the cluster's stem is within ``tp_gate`` of a true stem, that
tree is full in this frame, and the cluster's height is within ``1 - tp_min_height_ratio`` of the
true height (a crown clump or two merged trees miss it). One TP per tree and frame (closest
cluster first); every other cluster is a FP; a full tree with no TP is a FN (depth rule: full
already means inside the ROI; colour fallback: a full tree whose box lies in the ROI's image
window, drawn with the colour intrinsics when known, the whole image otherwise). This mirrors
orchard_pcp/evaluate.py, which has the owner image.

YOLO: the truth boxes that orchard_sim's dataset labelling rule would label (visible_fraction >=
``yolo_min_visible``, both box sides >= ``yolo_min_side`` of the image), matched at IoU 0.25 /
0.50 / 0.75 by orchard_yolo.metrics (score order, one to one); precision and recall over the
published detections (the node's confidence threshold applies), AP all-point interpolated over the
same detections ranked by score.
"""
import numpy as np

from orchard_pcp.evaluate import MatchConfig, roi_window
from orchard_yolo.metrics import IOU_THRESHOLDS, evaluate_detections

from .association import nearest_tree
from orchard_plumbing.transforms import invert


def is_full_tree(tb, min_visible, depth=False):
    """The colour rule (module docstring); depth=True also wants FrameTruth's in_depth_range."""
    return bool(tb.fully_in_view) and (bool(tb.in_depth_range) or not depth) and tb.visible_fraction >= min_visible


def depth_full_trees(truth_trees, truth_frame, T_map_depth, cfg):
    """Ids of the true trees whole inside PCP's input in this frame (module docstring, depth rule).

    truth_trees: {id: TruthTree}; truth_frame: its TruthBoxes give visible_fraction;
    T_map_depth: 4x4 pose of the depth optical frame (x right, y down, z forward) in the map."""
    visible = {t.tree_id: t.visible_fraction for t in truth_frame.trees}
    T_cam_map = invert(T_map_depth)
    cam = np.asarray(T_map_depth, dtype=np.float64)[:3, 3]
    ax, ay = np.radians(cfg.evaluation_roi_half_angle_x_deg), np.radians(cfg.evaluation_roi_half_angle_y_deg)
    margin = cfg.evaluation_roi_boundary_margin
    up = np.array([0.0, 0.0, 1.0])
    out = set()
    for tid, t in truth_trees.items():
        if visible.get(tid, 0.0) < cfg.evaluation_min_visible:
            continue
        if not all(np.isfinite(v) for v in (t.x, t.y, t.z, t.height)) or t.height <= 0:
            continue
        r = 0.5 * t.crown_width if np.isfinite(t.crown_width) and t.crown_width > 0 else 0.0
        base = np.array([t.x, t.y, t.z])
        sight = base - cam
        sight[2] = 0.0
        n = np.linalg.norm(sight)
        if n < 1e-6:
            continue
        sight /= n
        lateral = np.cross(up, sight) * r
        mid = base + 0.5 * t.height * up
        pts = np.array([base, base + t.height * up, mid - lateral, mid + lateral, mid - r * sight])
        q = pts @ T_cam_map[:3, :3].T + T_cam_map[:3, 3]
        x, y, z = q[:, 0], q[:, 1], q[:, 2]
        if np.any(z <= 0):
            continue
        inside = (np.all(z * np.sin(ax) - np.abs(x) * np.cos(ax) >= margin)
                  and np.all(z * np.sin(ay) - np.abs(y) * np.cos(ay) >= margin))
        if inside and z[4] >= cfg.evaluation_roi_z_min + margin and np.all(z[:2] <= cfg.evaluation_depth_max):
            out.add(tid)
    return out


def roi_filter(trees, intr, half_x_deg, half_y_deg):
    """The truth boxes inside the PCP ROI's image window; all of them when intr is None.
    intr: the colour camera (PinholeCamera)."""
    if intr is None:
        return list(trees)
    c0, c1, r0, r1 = roi_window(intr, MatchConfig(roi_half_angle_x_deg=half_x_deg,
                                                  roi_half_angle_y_deg=half_y_deg))
    return [t for t in trees if t.box[0] >= c0 and t.box[2] <= c1 and t.box[1] >= r0 and t.box[3] <= r1]


def score_clusters(stems_xy, heights, truth_frame, truth_trees, cfg, intr=None, T_map_depth=None):
    """{"tp", "fp", "fn", "full", "rule", "matched": [true tree id or -1 per cluster]} of one frame.

    stems_xy: (N, 2) cluster stems in the map; heights (N,); truth_trees: {id: TruthTree};
    T_map_depth: the cloud's pose (depth rule), None: the colour rule (module docstring)."""
    stems = np.asarray(stems_xy, dtype=np.float64).reshape(-1, 2)
    ids = sorted(truth_trees)
    txy = np.array([[truth_trees[i].x, truth_trees[i].y] for i in ids]).reshape(-1, 2)
    if T_map_depth is not None:
        full = depth_full_trees(truth_trees, truth_frame, T_map_depth, cfg)
        in_roi, rule = full, "depth"
    else:
        full_boxes = [t for t in truth_frame.trees if is_full_tree(t, cfg.evaluation_min_visible, depth=True)]
        full = {t.tree_id for t in full_boxes}
        in_roi = {t.tree_id for t in roi_filter(full_boxes, intr, cfg.evaluation_roi_half_angle_x_deg,
                                                cfg.evaluation_roi_half_angle_y_deg)}
        rule = "colour"
    near = nearest_tree(stems, txy, cfg.evaluation_tp_gate)
    dist = np.array([np.linalg.norm(stems[k] - txy[near[k]]) if near[k] >= 0 else np.inf
                     for k in range(len(stems))])
    matched = [-1] * len(stems)
    taken = set()
    for k in np.argsort(dist, kind="stable"):
        if near[k] < 0:
            continue
        tree = truth_trees[ids[near[k]]]
        h = heights[k]
        tol = (1.0 - cfg.evaluation_tp_min_height_ratio) * tree.height
        if tree.id in full and tree.id not in taken and np.isfinite(h) and abs(h - tree.height) <= tol:
            taken.add(tree.id)
            matched[k] = tree.id
    tp = len(taken)
    return dict(tp=tp, fp=len(stems) - tp, fn=len(in_roi - taken), full=sorted(full), rule=rule, matched=matched)


def yolo_truth_boxes(truth_frame, cfg, width=0, height=0):
    """(M, 4) truth boxes YOLO is scored against (the dataset's labelling rule, module docstring)."""
    out = []
    for t in truth_frame.trees:
        x0, y0, x1, y1 = t.box
        if t.visible_fraction < cfg.evaluation_yolo_min_visible:
            continue
        if width > 0 and height > 0 and min((x1 - x0) / width, (y1 - y0) / height) < cfg.evaluation_yolo_min_side:
            continue
        out.append((x0, y0, x1, y1))
    return np.array(out, dtype=np.float64).reshape(-1, 4)


class ClusterScore:
    """Running TP / FP / FN of a cluster method over frames."""

    def __init__(self):
        self.tp = self.fp = self.fn = self.frames = 0

    def add(self, s):
        self.tp += s["tp"]
        self.fp += s["fp"]
        self.fn += s["fn"]
        self.frames += 1

    def summary(self):
        return dict(frames=self.frames, tp=self.tp, fp=self.fp, fn=self.fn,
                    precision=self.tp / float(self.tp + self.fp) if self.tp + self.fp else None,
                    recall=self.tp / float(self.tp + self.fn) if self.tp + self.fn else None)


class YoloScore:
    """Per-frame YOLO detections and truth boxes; the table 1 figures at the paper's IoUs."""

    def __init__(self):
        self.detections, self.truth = [], []

    def add(self, boxes, scores, truth_boxes):
        b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
        s = np.asarray(scores, dtype=np.float64).reshape(-1, 1)
        self.detections.append(np.hstack([b, s, np.zeros_like(s)]))
        self.truth.append(np.asarray(truth_boxes, dtype=np.float64).reshape(-1, 4))

    @property
    def frames(self):
        return len(self.detections)

    def summary(self):
        res = evaluate_detections(self.detections, self.truth, conf_threshold=0.0, iou_thresholds=IOU_THRESHOLDS)
        keys = ("tp", "fp", "fn", "precision", "recall", "ap", "ground_truth")
        out = {k: {kk: v[kk] for kk in keys} for k, v in res.items()}
        out["frames"] = self.frames
        out["ap_interpolation"] = "all-point"
        return out
