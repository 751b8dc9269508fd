"""Section 8 scoring: clusters against the frame truth, precision, recall, per-tree height error."""
import numpy as np
from orchard_plumbing.camera import PinholeCamera

from orchard_pcp import evaluate as ev

INTR = dict(width=100, height=80, fx=50.0, fy=50.0, cx=49.5, cy=39.5)


def box(tree_id, x0, x1, y0, y1, full=True, in_range=1.0):
    return dict(tree_id=tree_id, x_min=x0, x_max=x1, y_min=y0, y_max=y1, fully_in_view=full,
                in_depth_range=False, visible_fraction=1.0, distance=2.0, height=2.0,
                in_range_fraction=in_range)


def points_on(owner_rows, owner_cols, z=2.0):
    """Optical-frame points that project onto the given pixels."""
    u = np.asarray(owner_cols, float)
    v = np.asarray(owner_rows, float)
    return np.stack([(u - INTR["cx"]) * z / INTR["fx"], (v - INTR["cy"]) * z / INTR["fy"],
                     np.full(len(u), z)], axis=1).astype(np.float32)


def test_label_points_projects_into_the_owner_image():
    owner = np.full((80, 100), -100, np.int16)
    owner[10:70, 40:60] = 3
    pts = points_on([20, 30, 5], [45, 50, 10])
    lab, rows = ev.label_points(pts, owner, PinholeCamera.from_fields(INTR))
    assert lab.tolist() == [3, 3, -100]
    assert rows.tolist() == [20, 30, 5]


def test_tp_fp_fn():
    owner = np.full((80, 100), -100, np.int16)
    owner[10:70, 30:45] = 1          # a full tree inside the ROI
    owner[10:70, 55:70] = 2          # another
    owner[70:80, :] = -1             # ground
    rec = dict(name="f", intrinsics=INTR, trees=[box(1, 30, 45, 10, 70), box(2, 55, 70, 10, 70),
                                                 box(4, 90, 100, 10, 70, full=False)])
    rows = np.repeat(np.arange(10, 70), 5)
    # cluster 0: all of tree 1 (TP); cluster 1: the top half of tree 2 only (FP, coverage);
    # cluster 2: trees 1 and 2 merged (FP); cluster 3 rejected by the pipeline (ignored).
    c0 = points_on(rows, np.tile(np.arange(31, 36), 60))
    c1 = points_on(rows[:120], np.tile(np.arange(56, 61), 24))
    c2 = np.concatenate([points_on(rows[:100], np.tile(np.arange(31, 36), 20)),
                         points_on(rows[:100], np.tile(np.arange(56, 61), 20))])
    pts = np.concatenate([c0, c1, c2, c0])
    ids = np.concatenate([np.full(len(c0), 0), np.full(len(c1), 1), np.full(len(c2), 2), np.full(len(c0), 3)])
    clusters = [dict(id=0, accepted=True, height=2.1, points=len(c0)),
                dict(id=1, accepted=True, height=1.0, points=len(c1)),
                dict(id=2, accepted=True, height=2.0, points=len(c2)),
                dict(id=3, accepted=False, height=2.0, points=len(c0))]
    cfg = ev.MatchConfig(roi_half_angle_x_deg=45.0, roi_half_angle_y_deg=45.0)
    s = ev.score_frame(rec, clusters, pts, ids, owner, cfg)
    assert (s.tp, s.fp, s.fn) == (1, 2, 1)       # tree 2 is in the ROI and was not found
    assert s.full_in_roi == 2
    assert [d["tp"] for d in s.detections] == [True, False, False]


def test_vegetation_at_the_foot_does_not_make_a_false_positive():
    owner = np.full((80, 100), -100, np.int16)
    owner[10:70, 30:45] = 1
    owner[55:70, 45:60] = -3         # a bush next to the stem
    rec = dict(name="f", intrinsics=INTR, trees=[box(1, 30, 45, 10, 70)])
    rows = np.repeat(np.arange(10, 70), 5)
    tree = points_on(rows, np.tile(np.arange(31, 36), 60))
    bush = points_on(np.repeat(np.arange(55, 70), 30), np.tile(np.arange(46, 58), 38)[:450])
    pts = np.concatenate([tree, bush])
    ids = np.zeros(len(pts), int)
    cfg = ev.MatchConfig(roi_half_angle_x_deg=45.0, roi_half_angle_y_deg=45.0)
    s = ev.score_frame(rec, [dict(id=0, accepted=True, height=2.0, points=len(pts))], pts, ids, owner, cfg)
    assert (s.tp, s.fp, s.fn) == (1, 0, 0)


def test_summary_heights_over_trees_seen_twice():
    f1 = ev.FrameScore("a", tp=1, fp=1, detections=[dict(tree=1, height=2.2, tp=True), dict(tree=5, height=1.0, tp=False)])
    f2 = ev.FrameScore("b", tp=2, fn=1, detections=[dict(tree=1, height=2.4, tp=True), dict(tree=2, height=1.4, tp=True)])
    s = ev.summarise([f1, f2], {1: 2.0, 2: 1.5, 5: 3.0}, {1: 2, 2: 2, 5: 1})
    assert (s["tp"], s["fp"], s["fn"]) == (3, 1, 1)
    assert abs(s["precision"] - 0.75) < 1e-9 and abs(s["recall"] - 0.75) < 1e-9
    h = s["height"]
    assert h["trees_detected"] == 2
    assert abs(h["mean_error_cm"] - 0.5 * (30.0 + 10.0)) < 1e-6   # tree 1: mean 2.3 vs 2.0; tree 2: 1.4 vs 1.5
    assert abs(h["bias_cm"] - 0.5 * (30.0 - 10.0)) < 1e-6


def test_stems_seen_alone_are_scored_by_the_tree_they_see_and_not_as_detections():
    owner = np.full((80, 100), -100, np.int16)
    owner[0:80, 30:45] = 1                       # tree 1 cut by the image: not full
    rec = dict(name="f", intrinsics=INTR, trees=[box(1, 30, 45, 0, 80, full=False)])
    stem = points_on(np.repeat(np.arange(40, 80), 3), np.tile(np.arange(36, 39), 40))
    ids = np.zeros(len(stem), int)
    cfg = ev.MatchConfig(roi_half_angle_x_deg=45.0, roi_half_angle_y_deg=45.0)
    clusters = [dict(id=0, accepted=False, height=1.0, points=len(stem), trunk_view="stem", trunk_diameter=0.07)]
    frames = [ev.score_frame(dict(rec, name="f%d" % k), clusters, stem, ids, owner, cfg) for k in range(2)]
    assert (frames[0].tp, frames[0].fp, frames[0].fn) == (0, 0, 0)
    assert frames[0].stem_views == [dict(tree=1, purity=1.0, trunk_diameter=0.07, points=len(stem))]
    err = ev.stem_view_errors(frames, {1: 0.06})
    assert err["trees"] == 1 and err["views"] == 2 and abs(err["bias_cm"] - 1.0) < 1e-9
    assert ev.stem_view_errors(frames[:1], {1: 0.06}) == dict(trees=0, views=1)   # one view: not scored
