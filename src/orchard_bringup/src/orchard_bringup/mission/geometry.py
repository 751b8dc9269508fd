"""Poses, paths and waypoint geometry of the mission: ROS-free."""
import math
from dataclasses import dataclass
from typing import List, Optional, Sequence

# A localised tree is orchard_mapping's record (what tree_localisation returns): id, x, y, row, height.
from orchard_mapping.evaluation import TreeXY as TreeEstimate  # noqa: F401 (re-exported)


@dataclass
class Pose:
    x: float
    y: float
    z: float
    yaw: float = 0.0     # rad, heading in the map

    def as_list(self):
        return [self.x, self.y, self.z, self.yaw]

    def xyz(self):
        return (self.x, self.y, self.z)


def angle_diff(a, b):
    """a - b wrapped to [-pi, pi)."""
    return (a - b + math.pi) % (2.0 * math.pi) - math.pi


def path_length(points: Sequence[Sequence[float]]) -> float:
    """Length (m) of a polyline of (x, y, z) or Pose."""
    pts = [p.xyz() if isinstance(p, Pose) else tuple(p[:3]) for p in points]
    return float(sum(math.dist(a, b) for a, b in zip(pts, pts[1:])))


def _point_segment_distance(p, a, b):
    ab = [b[i] - a[i] for i in range(3)]
    ap = [p[i] - a[i] for i in range(3)]
    denom = sum(v * v for v in ab)
    t = 0.0 if denom == 0.0 else max(0.0, min(1.0, sum(ab[i] * ap[i] for i in range(3)) / denom))
    return math.dist(p, [a[i] + t * ab[i] for i in range(3)])


def simplify_path(poses: List[Pose], tolerance: float) -> List[Pose]:
    """Douglas-Peucker on positions: drops poses within `tolerance` m of the line through the kept
    ones (the planner interpolates its paths every 0.25 m; one fly_to goal per pose would stop the
    drone at each). The first and last poses are always kept; tolerance 0 keeps only exact
    collinear drops."""
    if len(poses) <= 2:
        return list(poses)
    keep = [False] * len(poses)
    keep[0] = keep[-1] = True
    stack = [(0, len(poses) - 1)]
    while stack:
        i, j = stack.pop()
        worst, worst_k = -1.0, -1
        for k in range(i + 1, j):
            d = _point_segment_distance(poses[k].xyz(), poses[i].xyz(), poses[j].xyz())
            if d > worst:
                worst, worst_k = d, k
        if worst_k >= 0 and worst > tolerance:
            keep[worst_k] = True
            stack.append((i, worst_k))
            stack.append((worst_k, j))
    return [p for p, k in zip(poses, keep) if k]


def facing_tree(pose: Pose, trees: Sequence[TreeEstimate], max_range: float, hfov_deg: float) -> Optional[TreeEstimate]:
    """The tree a data-collection waypoint looks at: among the trees within max_range in front of
    it and inside the horizontal FoV, the one nearest to the optical axis (then the nearest)."""
    best, best_key = None, None
    half = math.radians(hfov_deg) / 2.0
    for t in trees:
        dx, dy = t.x - pose.x, t.y - pose.y
        dist = math.hypot(dx, dy)
        if dist > max_range or dist == 0.0:
            continue
        off = abs(angle_diff(math.atan2(dy, dx), pose.yaw))
        if off > half:
            continue
        key = (round(dist * math.sin(off), 3), dist)   # lateral offset from the axis, then range
        if best_key is None or key < best_key:
            best, best_key = t, key
    return best


def order_tour(waypoints: List[Pose], start: Optional[Pose], reverse_if_closer: bool) -> List[int]:
    """Indices of the tour. The waypoints come lane by lane in a snake (orchard_mapping's
    collection waypoints, sec. 4.3); the tour keeps that order, reversed when its last waypoint is
    nearer to the start than its first."""
    order = list(range(len(waypoints)))
    if reverse_if_closer and start is not None and len(waypoints) > 1:
        if math.dist(start.xyz(), waypoints[-1].xyz()) < math.dist(start.xyz(), waypoints[0].xyz()):
            order.reverse()
    return order


def trees_covered(truths, visited: Sequence[Pose], max_range: float, hfov_deg: float):
    """For each true tree (objects with id, x, y): the visited poses that see it within max_range
    and inside the horizontal FoV. Returns {tree id: [index into visited, ...]}."""
    half = math.radians(hfov_deg) / 2.0
    out = {}
    for t in truths:
        seen = []
        for i, p in enumerate(visited):
            dx, dy = t.x - p.x, t.y - p.y
            if math.hypot(dx, dy) <= max_range and abs(angle_diff(math.atan2(dy, dx), p.yaw)) <= half:
                seen.append(i)
        out[t.id] = seen
    return out


def decimate(points, step):
    """Points at least `step` m apart (the first and last kept)."""
    out = []
    for p in points:
        if not out or math.dist(out[-1][:3], p[:3]) >= step:
            out.append(list(p))
    if points and list(points[-1]) != out[-1]:
        out.append(list(points[-1]))
    return out
