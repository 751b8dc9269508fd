"""The mission executive's configuration (config/mission.yaml, `collection` section), validated.

Defaults follow the paper where it gives a number: data collection with the camera horizontal,
facing each tree (sec. 5, fig. 5); between-row flight on collision-free paths planned on the
OctoMap (sec. 4.4, MoveIt there, OMPL's RRTConnect here).
"""
import math
from dataclasses import dataclass, field, fields
from typing import List

from orchard_plumbing.params import ConfigError, check_choice, check_int, check_range, refuse_unknown

PLANNERS = ("RRTConnect", "RRTstar", "InformedRRTstar", "BITstar")
PREFIX = "collection/"     # the block's parameters are ~collection/* of nodes/mission


@dataclass
class PlanAttempt:
    planner: str                 # one of PLANNERS
    time_limit: float            # s (wall), (0, 600]


def _default_attempts():
    # A failed RRTConnect is retried with the optimising planners and more time.
    return [PlanAttempt("RRTConnect", 1.0), PlanAttempt("BITstar", 3.0), PlanAttempt("InformedRRTstar", 5.0)]


@dataclass
class MissionConfig:
    record_time: float = 2.0            # s (sim) of recording at each data-collection waypoint
    settle_time: float = 0.5            # s (sim) hovering with the camera on before recording
    speed: float = 1.0                  # m/s between the rows
    tolerance: float = 0.1              # m, fly_to tolerance of the path's intermediate poses
    waypoint_tolerance: float = 0.05    # m, fly_to tolerance at a data-collection waypoint
    gimbal_pitch: float = 0.0           # rad, camera pitch at the waypoints (0 = horizontal, sec. 5)
    plan_attempts: List[PlanAttempt] = field(default_factory=_default_attempts)
    path_simplify_tolerance: float = 0.02   # m, a path pose closer than this to the line of its neighbours is dropped
    camera_in_transit: bool = False     # render the camera between waypoints (slower; the map is not updated for planning)
    max_consecutive_fly_failures: int = 2   # after this many failed segments in a row, return home
    reverse_if_closer: bool = True      # start the tour at its end nearer to the drone
    return_altitude: float = 1.5        # m, altitude of the planned path home (then land)
    inject_plan_failure: List[int] = field(default_factory=list)   # tour indices whose attempts are made to fail
    inject_plan_failure_attempts: int = -1   # how many first attempts fail there; -1 = all
    max_range: float = 3.0              # m, depth range used to pair waypoints with trees (sec. 9)
    hfov_deg: float = 87.0              # deg, horizontal FoV used for the same (D435i depth)
    fusion_timeout: float = 10.0        # s (wall) to wait for /tree_fusion/save
    trail_step: float = 0.2             # m between recorded points of the flown path

    def validate(self):
        def rng(name, lo, hi, lo_open=False):
            check_range(PREFIX + name, getattr(self, name), lo, hi, low_open=lo_open)
        rng("record_time", 0.0, 3600.0, lo_open=True)
        rng("settle_time", 0.0, 600.0)
        rng("speed", 0.0, 20.0, lo_open=True)
        rng("tolerance", 0.0, 5.0, lo_open=True)
        rng("waypoint_tolerance", 0.0, 5.0, lo_open=True)
        rng("gimbal_pitch", -math.pi / 2, math.pi / 2)
        rng("path_simplify_tolerance", 0.0, 0.5)
        self.max_consecutive_fly_failures = check_int(PREFIX + "max_consecutive_fly_failures",
                                                      self.max_consecutive_fly_failures, 1, 1000)
        rng("return_altitude", 0.0, 100.0, lo_open=True)
        self.inject_plan_failure_attempts = check_int(PREFIX + "inject_plan_failure_attempts",
                                                      self.inject_plan_failure_attempts, -1, 1000)
        rng("max_range", 0.0, 100.0, lo_open=True)
        rng("hfov_deg", 0.0, 180.0, lo_open=True)
        rng("fusion_timeout", 0.0, 3600.0)
        rng("trail_step", 0.0, 10.0, lo_open=True)
        for name in ("camera_in_transit", "reverse_if_closer"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(PREFIX + name, getattr(self, name), "true or false")
        if not self.plan_attempts:
            raise ConfigError(PREFIX + "plan_attempts", self.plan_attempts,
                              "at least one {planner, time_limit}")
        for i, a in enumerate(self.plan_attempts):
            where = "%splan_attempts[%d]" % (PREFIX, i)
            check_choice(where + ".planner", a.planner, PLANNERS)
            check_range(where + ".time_limit", a.time_limit, 0.0, 600.0, low_open=True)
        for i in self.inject_plan_failure:
            if isinstance(i, bool) or not isinstance(i, int) or i < 0:
                raise ConfigError(PREFIX + "inject_plan_failure", self.inject_plan_failure, "tour indices >= 0")
        return self

    @classmethod
    def from_dict(cls, d):
        """From a parameter dict (unknown keys are refused: a typo must not pass silently)."""
        d = dict(d or {})
        refuse_unknown([f.name for f in fields(cls)], d, PREFIX)
        if "plan_attempts" in d:
            attempts = []
            for i, a in enumerate(d["plan_attempts"] or []):
                if not isinstance(a, dict) or set(a) - {"planner", "time_limit"} or "planner" not in a:
                    raise ConfigError("%splan_attempts[%d]" % (PREFIX, i), a, "{planner: NAME, time_limit: S}")
                attempts.append(PlanAttempt(a["planner"], a.get("time_limit", 1.0)))
            d["plan_attempts"] = attempts
        if "inject_plan_failure" in d:
            v = d["inject_plan_failure"]
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                v = [v]
            if isinstance(v, str):  # from a roslaunch arg: "1, 3" or "[1, 3]"
                v = [s for s in v.strip("[] ").replace(",", " ").split()]
            try:
                d["inject_plan_failure"] = [int(x) for x in v]
            except (TypeError, ValueError):
                raise ConfigError(PREFIX + "inject_plan_failure", v, "tour indices >= 0")
        return cls(**d).validate()

    def injected_failures(self, index) -> int:
        """How many first plan attempts of tour index `index` are made to fail (0 = none)."""
        if index not in self.inject_plan_failure:
            return 0
        return len(self.plan_attempts) if self.inject_plan_failure_attempts < 0 else self.inject_plan_failure_attempts
