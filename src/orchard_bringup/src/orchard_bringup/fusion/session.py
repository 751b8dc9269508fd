"""The state of one fusion run (live or bag): detection frames in, per-tree estimates, fused
detections and the section 8 figures out. ROS-free; nodes/tree_fusion feeds it.

Frames count only while the gate is open (``/mission/recording`` true at the frame's stamp, or
always with ``use_gate`` False). Every detection is put into the map with the camera pose at its
stamp and kept as a view; trees are (re)built from all views on demand, so a map that arrives
late still gets every view. PCP and YOLO frames are paired by stamp (``fused_pair_max_dt``) for
the fused detector; each frame is scored when its FrameTruth (same stamp) and the true trees are
known. Every buffer is bounded.
"""
import collections
import math

import numpy as np

from orchard_yolo.gate import GateTimeline

from . import frame_eval
from .association import leader_cluster, nearest_tree
from .fused_detector import fused_detection, gate_by_projection, gate_by_tree
from orchard_plumbing.transforms import invert, to_frame as to_map
from .records import DetectionFrame, finite
from .sides import row_directions, side_of, widest_side
from .tree_fusion import QUANTITIES, cut_floors, fuse, method_stats

PCP = "pcp"
FUSED = "fused"
STAMP_TOLERANCE = 1e-3    # s: the simulator stamps every stream of a frame with the same time
PENDING_MAX = 200         # frames waiting for their truth / their pair
MAX_VIEWS = 200000        # views kept (a long mission: about 10^4)


class MethodStats:
    def __init__(self):
        self.frames = 0
        self.detections = 0
        self.times = []

    def add(self, frame):
        self.frames += 1
        self.detections += len(frame.detections)
        if finite(frame.processing_time) and frame.processing_time >= 0:
            self.times.append(frame.processing_time)
            if len(self.times) > 100000:
                del self.times[:50000]

    def summary(self):
        t = np.array(self.times)
        out = dict(ran=True, frames=self.frames, detections=self.detections)
        if len(t):
            out["processing_ms"] = dict(mean=float(1000 * t.mean()), median=float(1000 * np.median(t)))
            out["fps"] = float(1.0 / t.mean()) if t.mean() > 0 else None
        else:
            out["processing_ms"] = dict(mean=None, median=None)
            out["fps"] = None
        return out


class FusionSession:
    def __init__(self, cfg, use_gate=True):
        self.cfg = cfg.validate()
        self.gate = GateTimeline(use_gate)
        self.map_trees = None          # [TruthTree] from /trees/map
        self.truth_trees = None        # {id: TruthTree} from /sim/ground_truth/trees
        self.color_intr = None         # the colour camera (orchard_plumbing PinholeCamera)
        self.views = []                # dicts: method, stamp, xy, values, confirmed
        self.stats = collections.OrderedDict()
        self.gated_frames = 0
        self.unpaired_pcp = 0
        self.truth_frames = collections.OrderedDict()    # stamp -> TruthFrame (bounded)
        self.seen = collections.Counter()                # true id -> colour frames it was full in (YOLO)
        self.seen_depth = collections.Counter()          # true id -> PCP frames it was full in (depth rule)
        self.depth_rule_frames = 0                       # PCP frames scored by the depth rule (had a pose)
        self.pending_eval = []                           # (kind, stamp, payload) waiting for truth
        self.pcp_waiting = collections.deque()           # PCP frames waiting for a YOLO pair
        self.yolo_recent = collections.deque(maxlen=30)  # (frame, T_camera_map, view indices)
        self.yolo_views_by_stamp = collections.OrderedDict()
        self.depth_pending = collections.OrderedDict()
        self.scores = {PCP: frame_eval.ClusterScore(), FUSED: frame_eval.ClusterScore()}
        self.yolo_scores = {}
        self.yolo_methods = []
        self._tree_cache = None
        self.default_yolo_method = "yolov3-tiny"
        self.truth_counts = collections.Counter(frames=0, boxes=0, fully_in_view=0, in_depth_range=0, visible=0,
                                                full=0)   # what the FrameTruth boxes were (diagnostics; full:
                                                          # the colour rule, YOLO's)

    # --- inputs ------------------------------------------------------------------------------
    def set_map(self, trees):
        self.map_trees = list(trees)
        self._tree_cache = None

    def set_truth(self, trees):
        self.truth_trees = {t.id: t for t in trees}
        self._flush_pending()

    def set_color_camera(self, cam):
        self.color_intr = cam

    def set_gate(self, stamp, value):
        self.gate.set(stamp, value)

    def add_truth_frame(self, tf):
        self.truth_frames[tf.stamp] = tf
        while len(self.truth_frames) > PENDING_MAX:
            self.truth_frames.popitem(last=False)
        if self.gate.open_at(tf.stamp):
            c = self.truth_counts
            c["frames"] += 1
            for t in tf.trees:
                c["boxes"] += 1
                c["fully_in_view"] += bool(t.fully_in_view)
                c["in_depth_range"] += bool(t.in_depth_range)
                c["visible"] += bool(t.visible_fraction >= self.cfg.evaluation_min_visible)
                c["full"] += frame_eval.is_full_tree(t, self.cfg.evaluation_min_visible)
                if frame_eval.is_full_tree(t, self.cfg.evaluation_min_visible):
                    self.seen[t.tree_id] += 1
        self._flush_pending()

    def add_pcp(self, frame):
        """A PCP DetectionFrame (T_map_frame at its stamp). Returns the fused DetectionFrames made."""
        if not self._count(PCP, frame):
            return []
        idx = [self._add_view(PCP, frame, d) for d in frame.detections]
        self._evaluate_later(PCP, frame.stamp, self._cluster_payload(frame))
        self.pcp_waiting.append((frame, idx))
        while len(self.pcp_waiting) > PENDING_MAX:
            self.pcp_waiting.popleft()
            self.unpaired_pcp += 1
        return self._pair()

    def add_yolo(self, frame, T_map_color=None):
        """A YOLO DetectionFrame (/yolo/detections, colour optical frame; T_map_frame its pose)."""
        method = frame.detections[0].method if frame.detections else None
        # A frame without detections carries no method name: the one seen before, else the default.
        method = method or (self.yolo_methods[0] if self.yolo_methods else self.default_yolo_method)
        if method not in self.yolo_methods:
            self.yolo_methods.append(method)
        if not self._count(method, frame):
            return []
        idx = [self._add_view(method, frame, d) for d in frame.detections]
        self.yolo_views_by_stamp[frame.stamp] = idx
        while len(self.yolo_views_by_stamp) > PENDING_MAX:
            self.yolo_views_by_stamp.popitem(last=False)
        dep = self.depth_pending.pop(frame.stamp, None)
        if dep is not None:
            self._attach_depth(idx, dep)
        boxes = [d.box for d in frame.detections]
        scores = [d.confidence for d in frame.detections]
        self._evaluate_later(method, frame.stamp, (boxes, scores))
        T = frame.T_map_frame if T_map_color is None else T_map_color
        self.yolo_recent.append((frame, None if T is None else invert(T), idx))
        return self._pair()

    def add_yolo_depth(self, frame):
        """/yolo/detections_depth: the same boxes with the stem-depth height (paired by stamp)."""
        idx = self.yolo_views_by_stamp.get(frame.stamp)
        if idx is None:
            self.depth_pending[frame.stamp] = frame
            while len(self.depth_pending) > PENDING_MAX:
                self.depth_pending.popitem(last=False)
        else:
            self._attach_depth(idx, frame)

    # --- internals ---------------------------------------------------------------------------
    def _count(self, method, frame):
        if not self.gate.open_at(frame.stamp):
            self.gated_frames += 1
            return False
        self.stats.setdefault(method, MethodStats()).add(frame)
        return True

    def _add_view(self, method, frame, d):
        if len(self.views) >= MAX_VIEWS:
            return -1
        p = to_map(frame.T_map_frame, d.position)
        height = d.height
        alt = d.height_alt
        if method != PCP and self.cfg.fusion_yolo_height == "depth":
            height, alt = alt, height
        camera = None if frame.T_map_frame is None else (float(frame.T_map_frame[0, 3]),
                                                         float(frame.T_map_frame[1, 3]))
        self.views.append(dict(method=method, stamp=frame.stamp, xy=(float(p[0]), float(p[1])),
                               values=dict(height=height, trunk_diameter=d.trunk_diameter, crown_width=d.width),
                               alt=alt, confirmed=False, hint=d.tree_id, camera=camera))
        self._tree_cache = None
        return len(self.views) - 1

    def _attach_depth(self, idx, frame):
        for k, d in zip(idx, frame.detections):
            if k < 0:
                continue
            v = self.views[k]
            if self.cfg.fusion_yolo_height == "depth":
                v["alt"], v["values"]["height"] = v["values"]["height"], d.height
            else:
                v["alt"] = d.height
            if not all(math.isfinite(c) for c in v["xy"]) and frame.T_map_frame is not None:
                p = to_map(frame.T_map_frame, d.position)
                v["xy"] = (float(p[0]), float(p[1]))

    def _cluster_payload(self, frame):
        stems = np.array([to_map(frame.T_map_frame, d.position)[:2] for d in frame.detections]).reshape(-1, 2)
        return stems, [d.height for d in frame.detections], frame.T_map_frame

    def _evaluate_later(self, kind, stamp, payload):
        self.pending_eval.append((kind, stamp, payload))
        self._flush_pending()
        if len(self.pending_eval) > PENDING_MAX:
            del self.pending_eval[:len(self.pending_eval) - PENDING_MAX]

    def _truth_at(self, stamp):
        if not self.truth_frames:
            return None
        tf = self.truth_frames.get(stamp)
        if tf is not None:
            return tf
        best = min(self.truth_frames, key=lambda s: abs(s - stamp))
        return self.truth_frames[best] if abs(best - stamp) <= STAMP_TOLERANCE else None

    def _flush_pending(self):
        if self.truth_trees is None:
            return
        keep = []
        for kind, stamp, payload in self.pending_eval:
            tf = self._truth_at(stamp)
            if tf is None:
                keep.append((kind, stamp, payload))
                continue
            if kind in (PCP, FUSED):
                stems, heights, T_map_depth = payload
                score = frame_eval.score_clusters(stems, heights, tf, self.truth_trees, self.cfg,
                                                  self.color_intr, T_map_depth)
                self.scores[kind].add(score)
                if kind == PCP and score["rule"] == "depth":
                    self.depth_rule_frames += 1
                    self.seen_depth.update(score["full"])   # fused frames are PCP frames: counted once
            else:
                boxes, scores = payload
                w = self.color_intr.width if self.color_intr else 0
                h = self.color_intr.height if self.color_intr else 0
                self.yolo_scores.setdefault(kind, frame_eval.YoloScore()).add(
                    boxes, scores, frame_eval.yolo_truth_boxes(tf, self.cfg, w, h))
        self.pending_eval = keep

    def _pair(self):
        """Fused DetectionFrames of the PCP frames that now have a YOLO frame within max_dt."""
        out = []
        keep = collections.deque()
        newest_yolo = max((f.stamp for f, _, _ in self.yolo_recent), default=-math.inf)
        for pcp, idx in self.pcp_waiting:
            best = None
            for y in self.yolo_recent:
                dt = abs(y[0].stamp - pcp.stamp)
                if dt <= self.cfg.fused_pair_max_dt and (best is None or dt < abs(best[0].stamp - pcp.stamp)):
                    best = y
            if best is not None:
                out.append(self._fuse(pcp, idx, best))
            elif newest_yolo > pcp.stamp + self.cfg.fused_pair_max_dt:
                self.unpaired_pcp += 1         # YOLO has moved past it: it will never pair
            else:
                keep.append((pcp, idx))
        self.pcp_waiting = keep
        return out

    def _fuse(self, pcp, pcp_idx, yolo_entry):
        yolo, T_camera_map, yolo_idx = yolo_entry
        cfg = self.cfg
        stems = [to_map(pcp.T_map_frame, d.position) for d in pcp.detections]
        ydets = yolo.detections
        yscores = [d.confidence for d in ydets]
        if self.color_intr is not None and T_camera_map is not None and pcp.T_map_frame is not None:
            intr = self.color_intr
            pairs, projected = gate_by_projection(stems, [d.height for d in pcp.detections],
                                                  [d.width for d in pcp.detections], [d.box for d in ydets],
                                                  yscores, T_camera_map, intr, cfg.fused_gate_iou,
                                                  cfg.fused_min_confidence, cfg.fused_crown_ratio)
            mode = "projection"
        else:
            ct = [self._tree_of(self.views[k]["xy"]) if k >= 0 else -1 for k in pcp_idx]
            yt = [self._tree_of(self.views[k]["xy"]) if k >= 0 else -1 for k in yolo_idx]
            pairs, projected, mode = gate_by_tree(ct, yt, yscores, cfg.fused_min_confidence), [None] * len(stems), "tree"
        fused = []
        for i, j, _ in sorted(pairs):
            if pcp_idx[i] >= 0:
                self.views[pcp_idx[i]]["confirmed"] = True
            tree = self._tree_of((stems[i][0], stems[i][1]))
            fused.append(fused_detection(pcp.detections[i], ydets[j], tree, cfg.fusion_sigma_floor_pcp,
                                         cfg.fusion_sigma_floor_yolo))
        frame = DetectionFrame(stamp=pcp.stamp, frame_id=pcp.frame_id, detections=fused,
                               processing_time=(pcp.processing_time or 0.0) + (yolo.processing_time or 0.0),
                               T_map_frame=pcp.T_map_frame)
        self.stats.setdefault(FUSED, MethodStats()).add(frame)
        self._evaluate_later(FUSED, frame.stamp, self._cluster_payload(frame))
        frame.gate_mode = mode
        frame.yolo_stamp = yolo.stamp
        frame.drawing = dict(pcp=[(projected[k], pcp.detections[k].height, any(p[0] == k for p in pairs))
                                  for k in range(len(projected))],
                             yolo=[(d.box, d.height, d.confidence) for d in ydets],
                             fused=[(d.box, d.height) for d in fused])
        return frame

    def _tree_of(self, xy):
        trees = self.trees_xy()
        if not len(trees[1]):
            return -1
        k = nearest_tree(np.array([xy]), trees[1], self.cfg.association_gate)[0]
        return int(trees[0][k]) if k >= 0 else -1

    def _truth_links(self, xy, truth_xy):
        """(K,) index of the true tree of each tree within the association gate, one to one
        (nearest pairs first): a true tree split into two estimated ones scores only once."""
        out = np.full(len(xy), -1, dtype=np.int64)
        if not len(xy) or not len(truth_xy):
            return out
        d = np.linalg.norm(xy[:, None, :] - truth_xy[None, :, :], axis=2)
        d[~np.isfinite(d)] = np.inf
        while True:
            i, j = np.unravel_index(int(np.argmin(d)), d.shape)
            if not d[i, j] <= self.cfg.association_gate:
                return out
            out[i] = j
            d[i, :] = np.inf
            d[:, j] = np.inf

    # --- outputs -----------------------------------------------------------------------------
    def trees_xy(self):
        """(ids (K,), xy (K, 2)) of the trees: the map's, else built from the views."""
        if self.map_trees:
            return (np.array([t.id for t in self.map_trees], dtype=np.int64),
                    np.array([[t.x, t.y] for t in self.map_trees]).reshape(-1, 2))
        if self._tree_cache is None:
            # PCP's stems locate trees (the YOLO position is a box centre at an estimated distance):
            # trees are built from the PCP views when there are any, the YOLO views attach to them.
            src = [v for v in self.views if v["method"] == PCP] or self.views
            xy = np.array([v["xy"] for v in src]).reshape(-1, 2)
            labels, centres = leader_cluster(xy, self.cfg.association_cluster_radius)
            counts = np.bincount(labels[labels >= 0], minlength=len(centres))
            keep = np.flatnonzero(counts >= self.cfg.association_min_views)
            self._tree_cache = (np.arange(len(keep), dtype=np.int64), centres[keep].reshape(-1, 2))
        return self._tree_cache

    def floors(self):
        f = {PCP: self.cfg.fusion_sigma_floor_pcp}
        for m in self.yolo_methods:
            f[m] = self.cfg.fusion_sigma_floor_yolo
        return f

    def trees(self):
        """Per-tree entries (perception.json "trees"), ordered by id."""
        ids, xy = self.trees_xy()
        vxy = np.array([v["xy"] for v in self.views]).reshape(-1, 2)
        gate = self.cfg.association_gate if self.map_trees else self.cfg.association_cluster_radius
        owner = nearest_tree(vxy, xy, gate) if len(xy) else np.full(len(vxy), -1)
        rows = {t.id: t.row for t in (self.map_trees or [])}
        truth_ids = sorted(self.truth_trees) if self.truth_trees else []
        truth_xy = np.array([[self.truth_trees[i].x, self.truth_trees[i].y] for i in truth_ids]).reshape(-1, 2)
        tmatch = self._truth_links(xy, truth_xy)
        floors = self.floors()
        k_mad = self.cfg.fusion_outlier_mad_k
        alt_name = "depth" if self.cfg.fusion_yolo_height == "paper" else "paper"
        row_dirs = row_directions(self.map_trees)
        out = []
        for k, tid in enumerate(ids):
            members = [self.views[i] for i in np.flatnonzero(owner == k)]
            entry = dict(id=int(tid), row=int(rows.get(int(tid), -1)), x=float(xy[k, 0]), y=float(xy[k, 1]))
            pcp_xy = [m["xy"] for m in members if m["method"] == PCP]
            if not self.map_trees and pcp_xy:       # built trees: the stem from PCP (the better locator),
                entry["x"], entry["y"] = (float(v) for v in np.median(pcp_xy, axis=0))   # robust to clumps
            t = self.truth_trees[truth_ids[tmatch[k]]] if tmatch[k] >= 0 else None
            entry["truth"] = None if t is None else dict(
                id=t.id, x=t.x, y=t.y, height=t.height, trunk_diameter=t.trunk_diameter, crown_width=t.crown_width)
            if t is not None and entry["row"] < 0:
                entry["row"] = t.row
            crown_from, crown_sides = widest_side_views(members, (entry["x"], entry["y"]),
                                                        row_dirs.get(entry["row"]))
            for q in QUANTITIES:
                per = {}
                for m in members:
                    if q == "crown_width" and m["method"] == PCP and id(m) not in crown_from:
                        continue
                    v = m["values"].get(q)
                    if finite(v):
                        per.setdefault(m["method"], []).append(float(v))
                    if q == "height" and m["method"] != PCP and finite(m["alt"]):
                        per.setdefault("%s/%s" % (m["method"], alt_name), []).append(float(m["alt"]))
                cut = cut_floors(q, floors)
                stats = {name: method_stats(v, k_mad, cut.get(name.split("/")[0], 0.0))
                         for name, v in sorted(per.items())}
                # Fused: PCP views the fused detector confirmed + every YOLO view (module docstring).
                fuse_in = {}
                conf = [float(m["values"][q]) for m in members
                        if m["method"] == PCP and m["confirmed"] and finite(m["values"].get(q))
                        and (q != "crown_width" or id(m) in crown_from)]
                if conf:
                    fuse_in[PCP] = conf
                for name in self.yolo_methods:
                    if name in per:
                        fuse_in[name] = per[name]
                if fuse_in:
                    stats[FUSED] = fuse(fuse_in, floors, k_mad, cut)
                if q == "trunk_diameter" and PCP in stats:
                    stats[PCP]["stem_views"] = stem_views(members)
                if q == "crown_width" and PCP in stats:
                    stats[PCP]["sides"] = crown_sides       # 2: the widest of both sides' views
                entry[q] = stats
            entry["n_views"] = len(members)
            out.append(entry)
        return out


def widest_side_views(members, tree_xy, row_direction):
    """(ids of the PCP views whose crown width counts, sides of the row they were seen from): the
    views of the side that reads widest when the tree was seen from both (fusion.sides)."""
    views = [m for m in members if m["method"] == PCP and finite(m["values"].get("crown_width"))]
    sides = [side_of(tree_xy, row_direction, m.get("camera")) for m in views]
    kept = {id(views[i]) for i in widest_side([m["values"]["crown_width"] for m in views], sides)}
    return kept, len({v for v in sides if v})


def stem_views(members):
    """How many of a tree's PCP views measured its trunk from the stem alone (no height: the tree
    was not whole in that view, a close trunk view or a tree cut by the image)."""
    return sum(1 for m in members if m["method"] == PCP and finite(m["values"].get("trunk_diameter"))
               and not finite(m["values"].get("height")))


def published_estimate(tree):
    """The fields /trees/fused publishes for one ``FusionSession.trees()`` entry: each quantity's
    fused mean, else PCP's, else the first method's (NaN when none), and the spread of that height."""
    def best(quantity):
        per_method = tree[quantity]
        return per_method.get("fused") or per_method.get("pcp") or next(iter(per_method.values()), {})

    def nan_if_none(value):
        return value if value is not None else float("nan")
    return dict(id=max(0, tree["id"]), row=tree["row"], x=tree["x"], y=tree["y"],
                height=nan_if_none(best("height").get("mean")),
                trunk_diameter=nan_if_none(best("trunk_diameter").get("mean")),
                crown_width=nan_if_none(best("crown_width").get("mean")), n_views=int(tree["n_views"]),
                height_sigma=nan_if_none(best("height").get("std")))
