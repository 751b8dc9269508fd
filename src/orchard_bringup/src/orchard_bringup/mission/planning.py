"""Plan retry policy: each segment is tried with the configured (planner, time limit)
attempts in order until one succeeds; a waypoint none reaches is skipped.

Fault injection for tests: the first N attempts of chosen tour indices get a goal raised 1000 m,
which /plan_path refuses on its real failure path (GOAL_OUT_OF_BOUNDS).
"""
from dataclasses import dataclass, field
from typing import Callable, List

from .geometry import Pose

INJECTED_GOAL_RAISE = 1000.0   # m: far above any planner's altitude_max


class PlannerUnavailable(RuntimeError):
    """The planning service is gone (its node died or left): no retry can succeed."""


@dataclass
class PlanReply:
    """What one /plan_path call returned."""
    success: bool
    message: str
    path: List[Pose] = field(default_factory=list)
    length: float = 0.0            # m
    planning_time: float = 0.0     # s


@dataclass
class AttemptRecord:
    planner: str
    time_limit: float
    success: bool
    message: str
    planning_time: float
    injected: bool


@dataclass
class PlanOutcome:
    success: bool
    reply: PlanReply
    planner: str
    attempts: List[AttemptRecord]
    planner_gone: bool = False     # the service is gone: the tour cannot go on

    @property
    def planning_time(self):
        return sum(a.planning_time for a in self.attempts)


def plan_with_retries(plan: Callable[[Pose, Pose, str, float], PlanReply], start: Pose, goal: Pose,
                      attempts, injected_failures=0, should_stop=lambda: False) -> PlanOutcome:
    """plan(start, goal, planner, time_limit) -> PlanReply, tried per attempt until one succeeds."""
    records = []
    reply = PlanReply(False, "no attempt made")
    used = ""
    for k, a in enumerate(attempts):
        if should_stop():
            break
        injected = k < injected_failures
        g = Pose(goal.x, goal.y, goal.z + INJECTED_GOAL_RAISE, goal.yaw) if injected else goal
        gone = False
        try:
            reply = plan(start, g, a.planner, a.time_limit)
        except PlannerUnavailable as exc:
            reply, gone = PlanReply(False, "planner unavailable: %s" % exc), True
        except Exception as exc:  # a failed call is one failed attempt, not a dead mission
            reply = PlanReply(False, "plan_path call failed: %s" % exc)
        used = a.planner
        records.append(AttemptRecord(a.planner, a.time_limit, reply.success,
                                     ("[injected] " if injected else "") + reply.message,
                                     reply.planning_time, injected))
        if gone:
            return PlanOutcome(False, reply, a.planner, records, planner_gone=True)
        if reply.success and reply.path:
            return PlanOutcome(True, reply, a.planner, records)
    return PlanOutcome(False, reply, used, records)
