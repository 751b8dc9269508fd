"""The paper's section 8 detection scoring, frame by frame against the simulator's per-frame truth
(orchard_msgs/FrameTruth on /sim/ground_truth/frame).

Full tree (sec. 8.1 "a full tree visible in the input"): ``fully_in_view`` (its unclipped box lies
inside the image) and ``in_depth_range`` (every point within the D435i's 3 m) and at least
``min_visible`` of it not hidden behind other objects (``visible_fraction``).

Clusters (PCP and the fused detector): FrameTruth has no per-pixel owner, so "a cluster holding
one full tree" is judged in the map: the cluster's stem is within ``tp_gate`` of a true stem, that
tree is full in this frame, and the cluster's height is within ``1 - tp_min_height_ratio`` of the
true height (a crown clump or two merged trees miss it). One TP per tree and frame (closest
cluster first); every other cluster is a FP; a full tree inside the PCP ROI's image window (its
box within orchard_pcp's frustum, drawn with the colour intrinsics when known, the whole image
otherwise) with no TP is a FN. This mirrors orchard_pcp/evaluate.py, which has the owner image.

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


def is_full_tree(tb, min_visible):
    return bool(tb.fully_in_view) and bool(tb.in_depth_range) and tb.visible_fraction >= min_visible


def roi_filter(trees, intr, half_x_deg, half_y_deg):
    """The truth boxes inside the PCP ROI's image window; all of them when intr is None.
    intr: dict fx, fy, cx, cy of the colour camera."""
    if intr is None:
        return list(trees)
    c0, c1, r0, r1 = roi_window(intr, MatchConfig(roi_half_angle_x_deg=half_x_deg,
                                                  roi_half_angle_y_deg=half_y_deg))
    return [t for t in trees if t.box[0] >= c0 and t.box[2] <= c1 and t.box[1] >= r0 and t.box[3] <= r1]


def score_clusters(stems_xy, heights, truth_frame, truth_trees, cfg, intr=None):
    """{"tp", "fp", "fn", "full", "matched": [true tree id or -1 per cluster]} of one frame.

    stems_xy: (N, 2) cluster stems in the map; heights (N,); truth_trees: {id: TruthTree}."""
    stems = np.asarray(stems_xy, dtype=np.float64).reshape(-1, 2)
    ids = sorted(truth_trees)
    txy = np.array([[truth_trees[i].x, truth_trees[i].y] for i in ids]).reshape(-1, 2)
    full_boxes = [t for t in truth_frame.trees if is_full_tree(t, cfg.evaluation_min_visible)]
    full = {t.tree_id for t in full_boxes}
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
    in_roi = {t.tree_id for t in roi_filter(full_boxes, intr, cfg.evaluation_roi_half_angle_x_deg,
                                            cfg.evaluation_roi_half_angle_y_deg)}
    tp = len(taken)
    return dict(tp=tp, fp=len(stems) - tp, fn=len(in_roi - taken), full=sorted(full), matched=matched)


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
