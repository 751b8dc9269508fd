"""The mission's bookkeeping and mission.json (schema: /work/notes/contracts.md, README).

Everything the executive learns goes through a MissionRecord; to_dict() is mission.json at any
moment, so a mission stopped half-way still writes a readable, partial file.
"""
import math
import os
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from orchard_plumbing import atomic_io
from .geometry import Pose, decimate

VISITED, SKIPPED, FAILED, PENDING = "visited", "skipped", "failed", "pending"


@dataclass
class WaypointLog:
    index: int                  # position in the tour
    tree_id: int                # estimated tree it faces, -1 when none
    pose: Pose
    status: str = PENDING       # visited | skipped (no plan) | failed (fly_to aborted) | pending
    planner: Optional[str] = None
    plan_time_s: float = 0.0    # all attempts of the segment
    path_length_m: Optional[float] = None   # planned
    message: str = ""
    hover: Optional[List[float]] = None     # [t_start, t_end] of the recording (sim s)
    attempts: List[dict] = field(default_factory=list)

    def to_dict(self):
        return {"index": self.index, "tree_id": self.tree_id, "pose": self.pose.as_list(), "status": self.status,
                "planner": self.planner, "plan_time_s": self.plan_time_s, "path_length_m": self.path_length_m,
                "message": self.message, "hover": self.hover, "attempts": self.attempts}


def _percentile(values, q):
    return float(np.percentile(values, q)) if values else None


def _finite(value):
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


class MissionRecord:
    def __init__(self, output, world=None, truth=None, trail_step=0.2):
        self.output = output
        self.world = dict(world or {})
        self.truth = list(truth or [])
        self.trail_step = trail_step
        self.finished = False
        self.stopped_in = None
        self.reason = None
        self.collisions = 0
        self.failed_goals = 0
        self.waypoints: List[WaypointLog] = []
        self.planned_paths: List[List[List[float]]] = []
        self.plan_times: List[float] = []         # s, every attempt
        self.retries = 0
        self.segments = 0
        self.planned = 0
        self.paths = {"scouting": [], "lane_pass": [], "collection": []}
        self.path_length = {"scouting": 0.0, "lane_pass": 0.0, "collection": 0.0}
        self.flight_time_s = None
        self.wall_time_s = None
        self.sim_time_s = None
        self.cpu_s = {}               # node -> CPU seconds at the end (or "in NODE" when it shares its process)
        self.peak_rss_mb = {}         # node -> largest resident MiB it had (or "in NODE", as cpu_s)
        self.files = {}
        self.localisation = None
        self.events = []          # (sim s, text): faults and decisions, in order
        self.fusion = None
        self.perception = None        # method -> frames sent while recording, answered, stopped (perception_health)
        self.recording = None         # why and when the recording halted for good (a full disk), or None
        self.report = None
        self.states = []

    # --- updates ---------------------------------------------------------------------------
    def event(self, t, text):
        self.events.append([t, text])

    def add_segment(self, outcome, waypoint: Optional[WaypointLog]):
        """One planned segment (a tour waypoint, or the way home when waypoint is None)."""
        self.segments += 1
        self.retries += max(0, len(outcome.attempts) - 1)
        self.plan_times.extend(a.planning_time for a in outcome.attempts)
        if outcome.success:
            self.planned += 1
            self.planned_paths.append([[p.x, p.y, p.z] for p in outcome.reply.path])
        if waypoint is not None:
            waypoint.planner = outcome.planner
            waypoint.plan_time_s = outcome.planning_time
            waypoint.attempts = [dict(a.__dict__) for a in outcome.attempts]
            if outcome.success:
                waypoint.path_length_m = outcome.reply.length
            else:
                waypoint.status = SKIPPED
                waypoint.message = "no plan after %d attempt(s): %s" % (len(outcome.attempts), outcome.reply.message)

    def set_path(self, name, points, flown_m):
        self.paths[name] = decimate([list(p) for p in points], self.trail_step)
        self.path_length[name] = float(flown_m)

    # --- output ----------------------------------------------------------------------------
    def count(self, status):
        return sum(1 for w in self.waypoints if w.status == status)

    def to_dict(self):
        ms = [t * 1000.0 for t in self.plan_times]
        rtf = (self.sim_time_s / self.wall_time_s) if self.sim_time_s and self.wall_time_s else None
        world = dict(self.world)
        world["trees"] = len(self.truth)
        return _finite({
            "world": world,
            "mission": {
                "finished": self.finished, "stopped_in": self.stopped_in, "reason": self.reason,
                "collisions": self.collisions, "skipped_waypoints": self.count(SKIPPED),
                "failed_goals": self.failed_goals, "visited_waypoints": self.count(VISITED),
                "failed_waypoints": self.count(FAILED), "waypoints": len(self.waypoints),
                "flight_time_s": self.flight_time_s, "wall_time_s": self.wall_time_s,
                "sim_time_s": self.sim_time_s, "real_time_factor": rtf,
                "cpu_s": dict(self.cpu_s),
                "cpu_s_per_sim_s": {k: v / self.sim_time_s for k, v in self.cpu_s.items()
                                    if isinstance(v, float) and self.sim_time_s},
                "peak_rss_mb": dict(self.peak_rss_mb),
                "path_length_m": dict(self.path_length),
                "planning": {"segments": self.segments, "planned": self.planned, "retries": self.retries,
                             "median_ms": _percentile(ms, 50), "p95_ms": _percentile(ms, 95),
                             "total_s": float(sum(self.plan_times))},
                "states": list(self.states), "events": list(self.events),
                "fusion": self.fusion, "perception": self.perception, "recording": self.recording,
                "report": self.report,
            },
            "waypoints": [w.to_dict() for w in self.waypoints],
            "paths": {"scouting": self.paths["scouting"], "lane_pass": self.paths["lane_pass"],
                      "collection": self.paths["collection"], "planned": self.planned_paths},
            "truth": self.truth,
            "localisation": self.localisation,
            "files": dict(self.files),
        })

    def write(self, name="mission.json"):
        path = os.path.join(self.output, name)
        write_json_atomic(path, self.to_dict())
        return path


def write_json_atomic(path, data):
    """Strict JSON (NaN refused), written atomically."""
    atomic_io.write_json(path, data)
