"""Unit tests of the mission core: states, configuration, geometry, retry policy, record."""
import json
import math
import os

import pytest

from orchard_bringup.mission.config import ConfigError, MissionConfig, PlanAttempt
from orchard_bringup.mission.geometry import (Pose, TreeEstimate, decimate, facing_tree, order_tour, path_length,
                                              simplify_path, trees_covered)
from orchard_bringup.mission.planning import INJECTED_GOAL_RAISE, PlanReply, plan_with_retries
from orchard_bringup.mission.record import MissionRecord, WaypointLog, write_json_atomic
from orchard_bringup.mission.states import State, StateMachine, TransitionError


def test_state_machine_follows_the_mission_and_refuses_jumps():
    sm = StateMachine()
    for s in ("TAKEOFF", "SCOUTING", "LOCALISING", "LANE_PASS", "LOCALISING", "PLANNING", "PLANNING", "FLYING",
              "HOVERING", "PLANNING", "RETURNING", "LANDING", "SAVING", "REPORTING", "DONE"):
        sm.go(s)
    assert sm.state is State.DONE
    with pytest.raises(TransitionError, match="DONE -> TAKEOFF"):
        sm.go(State.TAKEOFF)
    sm2 = StateMachine()
    with pytest.raises(TransitionError, match="INIT -> HOVERING"):
        sm2.go(State.HOVERING)


def test_every_airborne_state_can_return_home_and_abort():
    for s in ("SCOUTING", "LANE_PASS", "PLANNING", "FLYING", "HOVERING"):
        sm = StateMachine()
        sm.state = State(s)
        assert sm.airborne
        sm.go(State.RETURNING)
    sm = StateMachine()
    sm.go(State.ABORTED)
    assert sm.state is State.ABORTED


def test_config_defaults_are_valid_and_errors_name_the_field():
    cfg = MissionConfig().validate()
    assert [a.planner for a in cfg.plan_attempts] == ["RRTConnect", "BITstar", "InformedRRTstar"]
    with pytest.raises(ConfigError, match="record_time"):
        MissionConfig(record_time=0.0).validate()
    with pytest.raises(ConfigError, match=r"plan_attempts\[0\].planner"):
        MissionConfig.from_dict({"plan_attempts": [{"planner": "AStar", "time_limit": 1.0}]})
    with pytest.raises(ConfigError, match="unknown parameter .collection/record_tme.*record_time"):
        MissionConfig.from_dict({"record_tme": 2.0})
    with pytest.raises(ConfigError, match="inject_plan_failure"):
        MissionConfig.from_dict({"inject_plan_failure": ["x"]})


def test_config_injection_from_launch_strings():
    cfg = MissionConfig.from_dict({"inject_plan_failure": "[1, 3]", "inject_plan_failure_attempts": 1.0})
    assert cfg.inject_plan_failure == [1, 3]
    assert cfg.injected_failures(1) == 1 and cfg.injected_failures(2) == 0
    assert MissionConfig.from_dict({"inject_plan_failure": 2}).injected_failures(2) == 3   # -1 = every attempt


def test_simplify_path_drops_collinear_poses_keeps_corners():
    line = [Pose(0.25 * i, 0.0, 1.0) for i in range(9)] + [Pose(2.0, 0.25 * j, 1.0) for j in range(1, 9)]
    out = simplify_path(line, 0.02)
    assert [(p.x, p.y) for p in out] == [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0)]
    assert path_length(out) == pytest.approx(path_length(line))
    wiggle = [Pose(0, 0, 1), Pose(1, 0.05, 1), Pose(2, 0, 1)]
    assert len(simplify_path(wiggle, 0.02)) == 3 and len(simplify_path(wiggle, 0.1)) == 2


def test_facing_tree_picks_the_tree_on_the_optical_axis_within_range():
    trees = [TreeEstimate(1, 0.0, 0.0), TreeEstimate(2, 1.5, 0.0), TreeEstimate(3, 0.0, 8.0)]
    wp = Pose(1.5, 2.0, 1.2, -math.pi / 2)          # looking -y at tree 2
    assert facing_tree(wp, trees, 3.0, 87.0).id == 2
    assert facing_tree(Pose(1.5, 2.0, 1.2, math.pi / 2), trees, 3.0, 87.0) is None   # nothing behind... 8 m away
    assert facing_tree(wp, trees, 1.0, 87.0) is None


def test_order_tour_reverses_when_the_end_is_nearer():
    wps = [Pose(0, 0, 1), Pose(5, 0, 1), Pose(10, 0, 1)]
    assert order_tour(wps, Pose(-1, 0, 1), True) == [0, 1, 2]
    assert order_tour(wps, Pose(11, 0, 1), True) == [2, 1, 0]
    assert order_tour(wps, Pose(11, 0, 1), False) == [0, 1, 2]


def test_trees_covered():
    class T:
        def __init__(self, i, x, y):
            self.id, self.x, self.y = i, x, y
    cover = trees_covered([T(1, 0, 0), T(2, 10, 0)], [Pose(0, 2, 1, -math.pi / 2), Pose(10, 2, 1, math.pi / 2)], 3.0, 87.0)
    assert cover == {1: [0], 2: []}


def test_decimate_keeps_ends():
    pts = [(0.01 * i, 0, 0) for i in range(101)]
    out = decimate(pts, 0.2)
    assert out[0] == [0, 0, 0] and out[-1] == [1.0, 0, 0] and len(out) == 6


def _fake_planner(fail_planners=(), ceiling=10.0):
    calls = []

    def plan(start, goal, planner, time_limit):
        calls.append((planner, time_limit, goal.z))
        if goal.z > ceiling:
            return PlanReply(False, "GOAL_OUT_OF_BOUNDS: goal z %.1f above %.1f" % (goal.z, ceiling), planning_time=0.001)
        if planner in fail_planners:
            return PlanReply(False, "NO_SOLUTION_IN_TIME", planning_time=time_limit)
        return PlanReply(True, "", [start, goal], math.dist(start.xyz(), goal.xyz()), 0.01)
    return plan, calls


def test_retry_policy_tries_the_next_planner_with_more_time():
    plan, calls = _fake_planner(fail_planners=("RRTConnect",))
    attempts = MissionConfig().plan_attempts
    out = plan_with_retries(plan, Pose(0, 0, 1), Pose(3, 4, 1), attempts)
    assert out.success and out.planner == "BITstar" and out.reply.length == pytest.approx(5.0)
    assert [(c[0], c[1]) for c in calls] == [("RRTConnect", 1.0), ("BITstar", 3.0)]
    assert out.planning_time == pytest.approx(1.01)


def test_injected_failures_go_through_the_real_failure_path_then_recover():
    plan, calls = _fake_planner()
    attempts = [PlanAttempt("RRTConnect", 1.0), PlanAttempt("BITstar", 3.0)]
    out = plan_with_retries(plan, Pose(0, 0, 1), Pose(3, 4, 1), attempts, injected_failures=1)
    assert out.success and out.planner == "BITstar"
    assert calls[0][2] == pytest.approx(1.0 + INJECTED_GOAL_RAISE) and calls[1][2] == pytest.approx(1.0)
    assert out.attempts[0].injected and out.attempts[0].message.startswith("[injected] GOAL_OUT_OF_BOUNDS")
    every = plan_with_retries(plan, Pose(0, 0, 1), Pose(3, 4, 1), attempts, injected_failures=2)
    assert not every.success and "GOAL_OUT_OF_BOUNDS" in every.reply.message


def test_a_raising_plan_call_is_a_failed_attempt():
    def plan(*a):
        raise RuntimeError("service died")
    out = plan_with_retries(plan, Pose(0, 0, 1), Pose(1, 0, 1), [PlanAttempt("RRTConnect", 1.0)])
    assert not out.success and "service died" in out.reply.message


def test_record_counts_and_json_is_strict(tmp_path):
    rec = MissionRecord(str(tmp_path), world={"rows": 1}, truth=[{"id": 0, "x": 0.0, "y": 0.0}])
    plan, _ = _fake_planner(fail_planners=("RRTConnect", "BITstar", "InformedRRTstar"))
    a = WaypointLog(0, 5, Pose(0, 0, 1))
    rec.waypoints.append(a)
    rec.add_segment(plan_with_retries(plan, Pose(0, 0, 1), a.pose, MissionConfig().plan_attempts), a)
    assert a.status == "skipped" and "3 attempt(s)" in a.message
    rec.flight_time_s = float("nan")
    d = json.loads(open(rec.write()).read())
    m = d["mission"]
    assert m["skipped_waypoints"] == 1 and m["planning"]["retries"] == 2 and m["planning"]["planned"] == 0
    assert m["flight_time_s"] is None and d["world"]["trees"] == 1
    for key in ("finished", "stopped_in", "reason", "collisions", "failed_goals", "wall_time_s", "sim_time_s",
                "real_time_factor", "path_length_m", "planning"):
        assert key in m
    assert set(d) >= {"world", "mission", "waypoints", "paths", "truth", "files"}


def test_atomic_write_leaves_no_half_file(tmp_path):
    path = str(tmp_path / "x.json")
    write_json_atomic(path, {"a": 1})
    with pytest.raises(ValueError):
        write_json_atomic(path, {"a": float("nan")})
    assert json.load(open(path)) == {"a": 1}
    assert os.listdir(str(tmp_path)) == ["x.json"]
