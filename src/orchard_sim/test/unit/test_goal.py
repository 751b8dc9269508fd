"""Fly-to goal life cycle: validation messages, success, timeout, preemption, collision, landing."""
import math

import numpy as np
import pytest

from orchard_sim import goal as g
from orchard_sim.drone import DroneConfig, DroneState, KinematicDrone
from orchard_sim.goal import FlyToGoal, GoalTracker, land_goal, takeoff_goal, validate_goal
from orchard_sim.world import Primitives, World

BMIN = np.array([-5.0, -5.0, -1.0])
BMAX = np.array([40.0, 30.0, 10.0])
SLOPE_X = 0.02       # gently sloped ground, so "above ground" is not just z > 0


def make_world():
    return World(config=None, trees=[], primitives=Primitives(), slope_x=SLOPE_X,
                 bounds_min=BMIN, bounds_max=BMAX)


def ground(x, y):
    return float(make_world().ground_z(x, y))


def make_tracker(position=(0.0, 0.0, 2.0), landed=False, yaw=0.0, **cfg):
    world = make_world()
    drone = KinematicDrone(DroneConfig(**cfg), DroneState(np.array(position), yaw=yaw,
                                                          landed=landed))
    return GoalTracker(drone, world.ground_z, (world.bounds_min, world.bounds_max))


def run(tracker, now=0.0, dt=0.02, t_max=120.0, collision_at=None, collision="tree 3 trunk"):
    """Step the drone and update the tracker like the simulator loop; return (status, now)."""
    while now < t_max:
        tracker.drone.step(dt)
        now += dt
        hit = collision if collision_at is not None and now >= collision_at else None
        status = tracker.update(now, hit)
        if status.status != g.ACTIVE:
            return status, now
    raise AssertionError("goal still active at %.1f s" % now)


def check(goal, radius=0.3):
    return validate_goal(goal, BMIN, BMAX, ground, radius)


# ----------------------------------------------------------------------------------- validation
def test_valid_goal_passes():
    assert check(FlyToGoal(10, 5, 2, 0.5, speed=1.0, tolerance=0.1)) is None
    assert check(FlyToGoal(10, 5, 2, 0.5, gimbal_pitch=float("nan"))) is None


@pytest.mark.parametrize("field", ["x", "y", "z", "yaw", "speed", "tolerance"])
@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_values_rejected_by_name(field, bad):
    goal = FlyToGoal(10, 5, 2, 0.5, speed=1.0, tolerance=0.1)
    setattr(goal, field, bad)
    msg = check(goal)
    assert msg is not None
    assert ("goal %s " % field) in msg and "finite" in msg
    assert ("nan" if math.isnan(bad) else "inf") in msg


def test_infinite_gimbal_rejected():
    msg = check(FlyToGoal(10, 5, 2, 0.5, gimbal_pitch=float("inf")))
    assert msg is not None and "gimbal_pitch" in msg


def test_negative_speed_and_tolerance_rejected():
    assert "speed" in check(FlyToGoal(10, 5, 2, 0.0, speed=-1.0))
    assert "tolerance" in check(FlyToGoal(10, 5, 2, 0.0, tolerance=-0.1))


def test_a_goal_too_slow_to_end_is_rejected():
    assert "below the slowest a goal is flown at" in check(FlyToGoal(10, 5, 2, 0.0, speed=1e-6))
    assert check(FlyToGoal(10, 5, 2, 0.0, speed=0.0)) is None      # 0: the drone's maximum
    assert check(FlyToGoal(10, 5, 2, 0.0, speed=0.01)) is None


@pytest.mark.parametrize("axis,target,bounds", [
    ("x", (41.0, 5.0, 2.0), "[-5.000, 40.000]"),
    ("x", (-5.5, 5.0, 2.0), "[-5.000, 40.000]"),
    ("y", (10.0, 31.0, 2.0), "[-5.000, 30.000]"),
    ("z", (10.0, 5.0, 10.5), "[-1.000, 10.000]"),
])
def test_out_of_bounds_names_axis_and_bounds(axis, target, bounds):
    msg = check(FlyToGoal(*target, yaw=0.0))
    assert msg is not None
    assert ("goal %s =" % axis) in msg and "outside the world bounds" in msg and bounds in msg


def test_below_ground_plus_radius_rejected():
    x = 20.0                                   # ground here is 0.4 m
    assert ground(x, 0) == pytest.approx(0.4)
    assert check(FlyToGoal(x, 0, 0.4 + 0.31, 0.0)) is None
    msg = check(FlyToGoal(x, 0, 0.4 + 0.29, 0.0))
    assert msg is not None and "below the ground" in msg and "radius" in msg
    assert "below the ground" in check(FlyToGoal(x, 0, 0.2, 0.0))
    # A bigger drone needs more clearance.
    assert "below the ground" in check(FlyToGoal(x, 0, 0.4 + 0.45, 0.0), radius=0.5)


def test_landing_goal_may_reach_ground_but_not_below():
    x = 20.0
    assert check(FlyToGoal(x, 0, 0.4, 0.0, land=True)) is None
    msg = check(FlyToGoal(x, 0, 0.35, 0.0, land=True))
    assert msg is not None and "landing" in msg
    msg = check(FlyToGoal(x, 0, 3.0, 0.0, land=True))   # not a landing if it stays up
    assert msg is not None and "landing" in msg


def test_gimbal_outside_limits_rejected_by_tracker():
    tracker = make_tracker()
    ok, msg = tracker.start(FlyToGoal(1, 0, 2, 0.0, gimbal_pitch=2.0), 0.0)
    assert not ok and "gimbal" in msg
    assert not tracker.active


# ------------------------------------------------------------------------------------ lifecycle
@pytest.mark.parametrize("dt", [0.01, 0.05])
def test_goal_succeeds_with_message(dt):
    tracker = make_tracker()
    ok, msg = tracker.start(FlyToGoal(8, 4, 3, 1.0, speed=1.5), 0.0)
    assert ok, msg
    assert tracker.active
    d0 = tracker.feedback()
    assert d0 == pytest.approx(math.sqrt(64 + 16 + 1))
    status, now = run(tracker, dt=dt)
    assert status.status == g.SUCCEEDED
    assert status.message == "reached target within 0.10 m"
    assert np.linalg.norm(tracker.drone.state.position - [8, 4, 3]) <= 0.1
    assert now < tracker.timeout
    assert not tracker.active
    assert tracker.update(now + dt).status == g.IDLE      # terminal status reported once
    assert tracker.last_status.status == g.SUCCEEDED


def test_feedback_decreases_while_flying():
    tracker = make_tracker()
    tracker.start(FlyToGoal(10, 0, 2, 0.0), 0.0)
    last = tracker.feedback()
    now = 0.0
    for _ in range(300):
        tracker.drone.step(0.02)
        now += 0.02
        status = tracker.update(now)
        if status.status != g.ACTIVE:
            break
        assert status.distance == pytest.approx(tracker.feedback())
        assert tracker.feedback() <= last + 1e-12
        last = tracker.feedback()
    assert last < 10.0 - 1.0


def test_goal_tolerance_used():
    tracker = make_tracker()
    tracker.start(FlyToGoal(5, 0, 2, 0.0, tolerance=0.5), 0.0)
    status, _ = run(tracker)
    assert status.message == "reached target within 0.50 m"


def test_yaw_only_goal_succeeds_after_turn():
    tracker = make_tracker(yaw=0.0)
    tracker.start(FlyToGoal(0, 0, 2, 3.0), 0.0)
    status, now = run(tracker, dt=0.01)
    assert status.status == g.SUCCEEDED
    assert now >= (3.0 - 0.1) / 1.5 - 0.02         # it had to turn; yaw rate bounds the time
    assert abs(tracker.drone.state.yaw - 3.0) <= 0.1


def test_timeout_formula_and_abort():
    tracker = make_tracker(position=(0, 0, 2))
    tracker.start(FlyToGoal(30, 0, 2, 1.5, speed=1.0), 100.0)
    cfg = tracker.drone.config
    expected = cfg.goal_timeout_factor * (30 / 1.0 + 1.0 / cfg.max_accel + 1.5 / cfg.max_yaw_rate)
    assert tracker.timeout == pytest.approx(expected)
    # A stuck drone (never stepped): active up to the limit, aborted after it.
    assert tracker.update(100.0 + expected - 0.1).status == g.ACTIVE
    status = tracker.update(100.0 + expected + 0.5)
    assert status.status == g.ABORTED
    assert status.message.startswith("timeout after %.1f s (limit %.1f s" % (expected + 0.5, expected))
    assert not tracker.active


def test_timeout_minimum_and_vertical_limit():
    tracker = make_tracker(position=(0, 0, 2))
    tracker.start(FlyToGoal(1, 0, 2, 0.0), 0.0)
    assert tracker.timeout == pytest.approx(10.0)              # goal_timeout_min
    tracker = make_tracker(position=(0, 0, 1), goal_timeout_min=1.0)
    tracker.start(FlyToGoal(0, 0, 9, 0.0), 0.0)              # vertical: 1 m/s, not 2
    assert tracker.timeout == pytest.approx(3.0 * (8.0 / 1.0 + 1.0 / 2.0))


def test_timeout_when_drone_too_slow():
    # The drone flies, but far slower than the goal claims: it times out, then hovers.
    tracker = make_tracker(goal_timeout_min=1.0, goal_timeout_factor=1.0)
    tracker.start(FlyToGoal(20, 0, 2, 0.0), 0.0)
    tracker.drone.config.max_speed = 0.2                      # a crippled drone
    tracker.drone.target_speed = 0.2
    status, now = run(tracker)
    assert status.status == g.ABORTED and status.message.startswith("timeout after")
    assert now == pytest.approx(tracker.timeout, abs=0.05)


def test_preempt_stops_and_hovers():
    tracker = make_tracker()
    tracker.start(FlyToGoal(30, 0, 2, 0.0), 0.0)
    now = 0.0
    for _ in range(150):
        tracker.drone.step(0.02)
        now += 0.02
        assert tracker.update(now).status == g.ACTIVE
    status = tracker.preempt()
    assert status.status == g.PREEMPTED
    assert not tracker.active
    for _ in range(200):
        tracker.drone.step(0.02)
    assert tracker.drone.state.speed == 0.0
    assert tracker.drone.state.position[0] < 10.0             # did not carry on to the target
    assert tracker.update(now + 4.0).status == g.IDLE
    assert tracker.preempt().status == g.IDLE


def test_new_goal_preempts_active_one_and_rejected_goal_does_not():
    tracker = make_tracker()
    assert tracker.start(FlyToGoal(10, 0, 2, 0.0), 0.0)[0]
    ok, msg = tracker.start(FlyToGoal(10, 0, float("nan"), 0.0), 1.0)
    assert not ok and "goal z" in msg
    assert tracker.active and tracker.goal.x == 10          # the old goal carries on
    assert tracker.start(FlyToGoal(0, 5, 2, 0.0), 2.0)[0]
    assert tracker.last_status.status == g.PREEMPTED
    status, _ = run(tracker, now=2.0)
    assert status.status == g.SUCCEEDED
    assert np.linalg.norm(tracker.drone.state.position - [0, 5, 2]) <= 0.1


def test_collision_aborts_and_stops_drone():
    tracker = make_tracker()
    tracker.start(FlyToGoal(30, 0, 2, 0.0), 0.0)
    status, _ = run(tracker, collision_at=1.5)
    assert status.status == g.ABORTED
    assert status.message == "collision with tree 3 trunk"
    assert tracker.drone.state.speed == 0.0
    p = tracker.drone.state.position.copy()
    tracker.drone.step(0.02)
    assert np.array_equal(tracker.drone.state.position, p)


def test_takeoff_then_land_returns_to_ground():
    x, y = 20.0, 3.0
    z0 = ground(x, y)
    tracker = make_tracker(position=(x, y, z0), landed=True)
    drone = tracker.drone
    assert tracker.ground_contact_allowed
    ok, msg = tracker.start(takeoff_goal(drone.state, drone.config), 0.0)
    assert ok, msg
    status, now = run(tracker)
    assert status.status == g.SUCCEEDED
    assert not drone.state.landed
    assert drone.state.position[2] == pytest.approx(z0 + 1.5, abs=0.1)
    assert not tracker.ground_contact_allowed

    ok, msg = tracker.start(land_goal(drone.state, ground(*drone.state.position[:2])), now)
    assert ok, msg
    assert tracker.landing and tracker.ground_contact_allowed
    assert not drone.state.landed
    status, now = run(tracker, now=now)
    assert status.status == g.SUCCEEDED
    assert drone.state.landed
    assert drone.state.position[2] == pytest.approx(z0, abs=1e-9)
    assert drone.state.speed == 0.0


def test_takeoff_goal_from_ground_height_argument():
    state = DroneState(np.array([1.0, 2.0, 3.0]), yaw=0.7, landed=False)
    goal = takeoff_goal(state, DroneConfig(), ground_z=0.5)
    assert (goal.x, goal.y, goal.z, goal.yaw) == (1.0, 2.0, 2.0, pytest.approx(0.7))
    assert not goal.land
    goal = land_goal(state, 0.5)
    assert goal.land and goal.z == 0.5
