"""The fused detector the paper's conclusion proposes (sec. 9): YOLO boxes gate which point cloud
clusters are trees, so the clusters keep the point cloud's geometry (stem, height) at close to
YOLO's precision.

Gate (``mode="projection"``, the default whenever the colour camera's intrinsics and pose are
known): each accepted PCP cluster is drawn into the YOLO frame's colour image as the box of a tree
standing at its stem with its height and crown width (geometry.cluster_box, from the map frame, so
a YOLO frame a few ms away on a moving drone still lines up); it is a tree when its stem column
lies inside a YOLO box (score >= min_confidence) and the two overlap vertically by >= gate_iou
(1-D IoU of the rows). Only rows count: the cluster's crown width, seen from one side and thinned
by the outlier filter, is far narrower than a box that holds every twig (measured in fusion.test:
a full-box IoU rejected most true clusters of leafless trees). Matching is one to one, best overlap
first: a tree split into two clusters keeps only the one that spans its box. Without intrinsics or
poses (``mode="tree"``) a cluster is kept when a YOLO detection of the same frame is associated
with the same tree (association.py), also one to one.

The fused detection is the PCP cluster (position, trunk, point count) with the gating box, the
box's score as confidence, and the height of both views combined by inverse variance with the
methods' sigma floors (tree_fusion.py).
"""
import math

import numpy as np

from .geometry import cluster_box
from .records import Detection, finite

METHOD = "fused"


def _greedy_pairs(score, threshold):
    """[(i, j, score)] one-to-one, highest score first, score >= threshold."""
    pairs = []
    if score.size == 0:
        return pairs
    s = score.copy()
    while True:
        k = int(np.argmax(s))
        i, j = np.unravel_index(k, s.shape)
        if not s[i, j] >= threshold or s[i, j] < 0:
            return pairs
        pairs.append((int(i), int(j), float(s[i, j])))
        s[i, :] = -1.0
        s[:, j] = -1.0


def gate_by_projection(stems_map, heights, widths, yolo_boxes, yolo_scores, T_camera_map, intr,
                       gate_iou, min_confidence, crown_ratio):
    """[(cluster index, yolo index, row overlap)] of the clusters a YOLO box confirms, and the projected
    boxes (None where a cluster cannot be drawn)."""
    projected = []
    for stem, h, w in zip(stems_map, heights, widths):
        if not finite(w) or w <= 0:
            w = crown_ratio * h if finite(h) else float("nan")
        projected.append(cluster_box(T_camera_map, stem, h, w, intr) if finite(h) else None)
    boxes = np.asarray(yolo_boxes, dtype=np.float64).reshape(-1, 4)
    scores = np.asarray(yolo_scores, dtype=np.float64).reshape(-1)
    iou = np.full((len(projected), len(boxes)), -1.0)
    for k, p in enumerate(projected):
        if p is None:
            continue
        stem_u = 0.5 * (p[0] + p[2])
        inter = np.clip(np.minimum(p[3], boxes[:, 3]) - np.maximum(p[1], boxes[:, 1]), 0, None)
        union = np.maximum(p[3], boxes[:, 3]) - np.minimum(p[1], boxes[:, 1])
        rows = np.where(union > 0, inter / np.maximum(union, 1e-9), 0.0)
        inside = (stem_u >= boxes[:, 0]) & (stem_u <= boxes[:, 2])
        iou[k] = np.where(inside, rows, -1.0)
    iou[:, scores < min_confidence] = -1.0
    return _greedy_pairs(iou, max(gate_iou, 1e-12)), projected


def gate_by_tree(cluster_trees, yolo_trees, yolo_scores, min_confidence):
    """[(cluster index, yolo index, 1.0)]: the same associated tree (>= 0), one to one."""
    same = np.full((len(cluster_trees), len(yolo_trees)), -1.0)
    for i, t in enumerate(cluster_trees):
        for j, u in enumerate(yolo_trees):
            if t >= 0 and t == u and yolo_scores[j] >= min_confidence:
                same[i, j] = float(yolo_scores[j])    # the best-scored box of the tree first
    return [(i, j, 1.0) for i, j, _ in _greedy_pairs(same, 0.0)]


def combine_height(h_pcp, h_yolo, sigma_pcp, sigma_yolo):
    """Inverse-variance mean of the two heights of one frame (either may be NaN)."""
    if not finite(h_yolo):
        return h_pcp
    if not finite(h_pcp):
        return h_yolo
    wp, wy = 1.0 / sigma_pcp ** 2, 1.0 / sigma_yolo ** 2
    return (wp * h_pcp + wy * h_yolo) / (wp + wy)


def fused_detection(pcp, yolo, tree_id, sigma_pcp, sigma_yolo):
    """Detection (method "fused") of a PCP cluster confirmed by a YOLO detection."""
    width = pcp.width if finite(pcp.width) else yolo.width
    return Detection(method=METHOD, confidence=float(yolo.confidence), position=tuple(pcp.position),
                     height=float(combine_height(pcp.height, yolo.height, sigma_pcp, sigma_yolo)),
                     width=float(width) if finite(width) else math.nan,
                     trunk_diameter=pcp.trunk_diameter, distance=pcp.distance, box=tuple(yolo.box),
                     point_count=pcp.point_count, tree_id=int(tree_id))
