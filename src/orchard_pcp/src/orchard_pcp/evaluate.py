"""The paper's section 8 evaluation of the point cloud pipeline on simulated frames.

Detection (sec. 8.1, adapted to clusters as the paper does):

* a cluster that passed every check (a detection) is a **TP** when it holds one full tree: of its
  points on orchard trees (the owner image of the frame, point by point through the camera
  projection) at least ``purity`` belong to one tree (no second tree merged in; ground vegetation
  at its foot does not count against it), that tree is fully in view (its box inside the image,
  ``min_in_range`` of its pixels within the depth range) and the cluster covers at least
  ``coverage`` of the tree's image rows; one TP per tree and frame;
* every other detection is a **FP**;
* a full tree inside the ROI (its box within the ROI's image window) with no TP is a **FN**.

precision = TP / (TP + FP), recall = TP / (TP + FN) (eq. 2, 3).

Height (sec. 8.1, table 2): for each tree seen in more than one frame and detected at least once,
the mean of its TP heights against the truth; mean absolute error and its standard deviation over
the trees (also the signed mean and the RMSE). The trunk diameter (0.3 m above the ground) and
the crown width (beyond the paper) are scored the same way.
"""
import json
import math
import os
import subprocess
from dataclasses import asdict, dataclass, field

import numpy as np
from orchard_plumbing.camera import EDGE_OFFSET, PinholeCamera

from .frames_folder import load_index, load_owner


@dataclass
class MatchConfig:
    purity: float = 0.8          # share of a cluster's tree points on its dominant tree
    coverage: float = 0.7        # share of the tree's image rows the cluster spans
    min_in_range: float = 0.8    # share of a tree's pixels within the depth range: "full"
    roi_half_angle_x_deg: float = 25.0   # the pipeline's ROI, for the FN count (roi/*)
    roi_half_angle_y_deg: float = 29.0


@dataclass
class FrameScore:
    name: str
    tp: int = 0
    fp: int = 0
    fn: int = 0
    full_in_roi: int = 0
    full_in_image: int = 0
    detections: list = field(default_factory=list)   # (tree id or -1, height, verdict)
    stem_views: list = field(default_factory=list)   # stems measured alone: tree, diameter, purity


def read_cluster_points(path):
    """(N, 3) float32 points and (N,) int cluster ids of a pcp_cli --dump-clusters file."""
    if not os.path.exists(path):
        return np.zeros((0, 3), np.float32), np.zeros(0, np.int64)
    rec = np.fromfile(path, dtype=np.float32).reshape(-1, 4)
    return rec[:, :3], rec[:, 3].astype(np.int64)


def label_points(points, owner, intr):
    """Owner id (H, W image) under each optical-frame point, -100 when it projects outside."""
    if len(points) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    z = points[:, 2]
    ok = z > 1e-6
    u = np.full(len(points), -1, np.int64)
    v = np.full(len(points), -1, np.int64)
    u[ok] = np.rint(intr.fx * points[ok, 0] / z[ok] + intr.cx).astype(np.int64)
    v[ok] = np.rint(intr.fy * points[ok, 1] / z[ok] + intr.cy).astype(np.int64)
    h, w = owner.shape
    inside = ok & (u >= 0) & (u < w) & (v >= 0) & (v < h)
    lab = np.full(len(points), -100, np.int64)
    lab[inside] = owner[v[inside], u[inside]]
    # A point moved off a thin branch onto the sky behind it: take a tree in its 3x3 window.
    sky = inside & (lab == -100)
    if sky.any():
        for dv in (-1, 0, 1):
            for du in (-1, 0, 1):
                vv = np.clip(v + dv, 0, h - 1)
                uu = np.clip(u + du, 0, w - 1)
                cand = np.where(sky, owner[vv, uu], -100)
                take = sky & (lab == -100) & (cand >= 0)
                lab[take] = cand[take]
    return lab, v


def roi_window(intr, cfg):
    """(col_min, col_max, row_min, row_max) in pixel-edge coordinates of the frustum ROI."""
    hx = intr.fx * math.tan(math.radians(cfg.roi_half_angle_x_deg))
    hy = intr.fy * math.tan(math.radians(cfg.roi_half_angle_y_deg))
    cx, cy = intr.cx + EDGE_OFFSET, intr.cy + EDGE_OFFSET
    return cx - hx, cx + hx, cy - hy, cy + hy


def is_full(box, cfg):
    return bool(box["fully_in_view"]) and box.get("in_range_fraction", 0.0) >= cfg.min_in_range


def score_frame(record, clusters_json, points, ids, owner, cfg):
    """FrameScore of one frame: the pipeline's clusters (JSON) against the frame truth."""
    intr = PinholeCamera.from_fields(record["intrinsics"])
    boxes = {b["tree_id"]: b for b in record["trees"]}
    full = {t for t, b in boxes.items() if is_full(b, cfg)}
    c0, c1, r0, r1 = roi_window(intr, cfg)
    in_roi = {t for t in full if boxes[t]["x_min"] >= c0 and boxes[t]["x_max"] <= c1
              and boxes[t]["y_min"] >= r0 and boxes[t]["y_max"] <= r1}
    score = FrameScore(record["name"], full_in_roi=len(in_roi), full_in_image=len(full))
    labels, rows = label_points(points, owner, intr)
    matched = set()
    for c in clusters_json:
        if c.get("trunk_view") == "stem":
            score.stem_views.append(_stem_view(c, labels[ids == c["id"]]))
        if not c["accepted"]:
            continue
        sel = ids == c["id"]
        lab = labels[sel]
        known = lab[lab != -100]
        tree, purity, share, cover = -1, 0.0, 0.0, 0.0
        if len(known):
            trees, counts = np.unique(known[known >= 0], return_counts=True)
            if len(trees):
                k = int(np.argmax(counts))
                tree = int(trees[k])
                purity = counts[k] / float(counts.sum())
                share = counts[k] / float(len(known))
                r = rows[sel][lab == tree]
                b = boxes.get(tree)
                if b is not None and len(r):
                    cover = (r.max() - r.min() + 1) / max(1.0, b["y_max"] - b["y_min"])
        ok = (tree >= 0 and purity >= cfg.purity and cover >= cfg.coverage and tree in full
              and tree not in matched)
        if ok:
            matched.add(tree)
            score.tp += 1
        else:
            score.fp += 1
        score.detections.append(dict(tree=tree, height=c["height"], tp=bool(ok), purity=round(purity, 3),
                                     share=round(share, 3), coverage=round(cover, 3), points=c["points"],
                                     trunk_diameter=c.get("trunk_diameter"), crown_width=c.get("crown_width")))
    score.fn = len(in_roi - matched)
    return score


def _stem_view(cluster, lab):
    """A stem measured alone (a tree not seen whole): the tree most of its labelled points see."""
    known = lab[lab >= 0]
    tree, purity = -1, 0.0
    if len(known):
        trees, counts = np.unique(known, return_counts=True)
        k = int(np.argmax(counts))
        tree, purity = int(trees[k]), counts[k] / float(len(known))
    return dict(tree=tree, purity=round(purity, 3), trunk_diameter=cluster.get("trunk_diameter"),
                points=cluster["points"])


def stem_view_errors(frames, truth, min_purity=0.8, min_views=2):
    """Trunk diameter error of the stems measured alone, per tree (the mean of its views, trees
    with at least min_views views of purity >= min_purity)."""
    per_tree = {}
    for f in frames:
        for v in f.stem_views:
            d = v.get("trunk_diameter")
            if v["tree"] >= 0 and v["purity"] >= min_purity and d is not None and np.isfinite(d):
                per_tree.setdefault(v["tree"], []).append(d)
    errs = np.array([np.mean(v) - truth[t] for t, v in per_tree.items()
                     if len(v) >= min_views and t in truth and np.isfinite(truth[t])])
    views = sum(len(f.stem_views) for f in frames)
    if not len(errs):
        return dict(trees=0, views=views)
    return dict(trees=int(len(errs)), views=views, mean_error_cm=float(100 * np.mean(np.abs(errs))),
                std_cm=float(100 * np.std(np.abs(errs), ddof=1)) if len(errs) > 1 else float("nan"),
                bias_cm=float(100 * np.mean(errs)))


def find_cli():
    """pcp_cli of the built workspace (devel or install space on CMAKE_PREFIX_PATH)."""
    for prefix in os.environ.get("CMAKE_PREFIX_PATH", "").split(":"):
        exe = os.path.join(prefix, "lib", "orchard_pcp", "pcp_cli")
        if prefix and os.access(exe, os.X_OK):
            return exe
    raise RuntimeError("pcp_cli not found: build the workspace and source devel/setup.bash")


def run_pipeline(folder, work, cli=None, params=None, sets=(), fast=False):
    """Runs pcp_cli on every frame of ``folder``; returns {frame name: result JSON}."""
    os.makedirs(work, exist_ok=True)
    cmd = [cli or find_cli(), folder, "--dump-clusters", work]
    if params:
        cmd += ["--params", params]
    for s in sets:
        cmd += ["--set", s]
    if fast:
        cmd.append("--fast")
    out = subprocess.run(cmd, check=True, stdout=subprocess.PIPE).stdout
    doc = json.loads(out)
    results = {}
    for fr in doc["frames"]:
        name = os.path.splitext(os.path.basename(fr["source"]))[0]
        results[name] = fr
    return results, doc["summary"]


def evaluate_folder(folder, results, work, cfg=MatchConfig()):
    """Scores and per-tree heights of one dataset folder; ``results`` from run_pipeline."""
    index = load_index(folder)
    truth_height = {t["id"]: t["height"] for t in index["world_trees"]}
    frames = []
    for rec in index["frames"]:
        res = results.get(rec["name"])
        if res is None:
            continue
        points, ids = read_cluster_points(os.path.join(work, rec["name"] + "_clusters.bin"))
        owner = load_owner(folder, rec)
        frames.append(score_frame(rec, res["clusters"], points, ids, owner, cfg))
    seen = {}
    for rec in index["frames"]:
        for b in rec["trees"]:
            if is_full(b, cfg):
                seen[b["tree_id"]] = seen.get(b["tree_id"], 0) + 1
    return frames, truth_height, seen


def truth_trees(folder):
    """{tree id: the world's truth of the tree} of a dataset folder."""
    return {t["id"]: t for t in load_index(folder)["world_trees"]}


def _dimension_errors(frames, key, truth, seen):
    """Per-tree mean of a measured dimension (TP detections) against the truth: mean absolute
    error, its std and the signed mean (cm); NaN estimates are left out."""
    per_tree = {}
    for f in frames:
        for d in f.detections:
            v = d.get(key)
            if d["tp"] and v is not None and np.isfinite(v):
                per_tree.setdefault(d["tree"], []).append(v)
    errs = np.array([np.mean(v) - truth[t] for t, v in per_tree.items()
                     if seen.get(t, 0) >= 2 and t in truth and np.isfinite(truth[t])])
    if not len(errs):
        return dict(trees=0)
    return dict(trees=int(len(errs)), mean_error_cm=float(100 * np.mean(np.abs(errs))),
                std_cm=float(100 * np.std(np.abs(errs), ddof=1)) if len(errs) > 1 else float("nan"),
                bias_cm=float(100 * np.mean(errs)))


def summarise(frames, truth_height, seen, truth_trees=None):
    """Detection counts, precision, recall and the height error (and, given the world's trees,
    the trunk diameter and crown width errors) of scored frames."""
    tp = sum(f.tp for f in frames)
    fp = sum(f.fp for f in frames)
    fn = sum(f.fn for f in frames)
    per_tree = {}
    for f in frames:
        for d in f.detections:
            if d["tp"]:
                per_tree.setdefault(d["tree"], []).append(d["height"])
    errors = []
    trees = []
    for t, hs in sorted(per_tree.items()):
        if seen.get(t, 0) < 2:
            continue
        est = float(np.mean(hs))
        err = est - truth_height[t]
        errors.append(err)
        trees.append(dict(tree=t, truth=round(truth_height[t], 4), estimate=round(est, 4),
                          detections=len(hs), error_cm=round(100 * err, 2)))
    errors = np.array(errors)
    out = dict(
        frames=len(frames), trees_in_frames=len(seen), tp=tp, fp=fp, fn=fn,
        precision=tp / float(tp + fp) if tp + fp else float("nan"),
        recall=tp / float(tp + fn) if tp + fn else float("nan"),
        full_trees_in_roi=sum(f.full_in_roi for f in frames),
        height=dict(
            trees_detected=len(errors),
            mean_error_cm=float(100 * np.mean(np.abs(errors))) if len(errors) else float("nan"),
            std_cm=float(100 * np.std(np.abs(errors), ddof=1)) if len(errors) > 1 else float("nan"),
            bias_cm=float(100 * np.mean(errors)) if len(errors) else float("nan"),
            rmse_cm=float(100 * np.sqrt(np.mean(errors ** 2))) if len(errors) else float("nan"),
            per_tree=trees))
    if truth_trees:
        out["trunk_diameter"] = _dimension_errors(
            frames, "trunk_diameter", {t: v["trunk_diameter"] for t, v in truth_trees.items()}, seen)
        out["crown_width"] = _dimension_errors(
            frames, "crown_width", {t: v["crown_width"] for t, v in truth_trees.items()}, seen)
        out["trunk_diameter_stem_views"] = stem_view_errors(
            frames, {t: v["trunk_diameter"] for t, v in truth_trees.items()})
    return out


def match_config_dict(cfg):
    return asdict(cfg)
