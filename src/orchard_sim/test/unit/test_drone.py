"""Kinematic drone: reaches its targets, never breaks a limit, never overshoots, rejects bad configs."""
import dataclasses
import math
import os

import numpy as np
import pytest
import yaml

from orchard_plumbing.params import ConfigError
from orchard_sim.drone import (DroneConfig, DroneState, KinematicDrone, braking_speed,
                               wrap_angle)

EPS = 1e-9
CONFIG_YAML = os.path.join(os.path.dirname(__file__), "..", "..", "config", "drone.yaml")


def make_drone(position=(0.0, 0.0, 2.0), yaw=0.0, gimbal=0.0, landed=False, **cfg):
    return KinematicDrone(DroneConfig(**cfg), DroneState(np.array(position), yaw=yaw,
                                                         gimbal_pitch=gimbal, landed=landed))


def fly(drone, dt, t_max, tolerance=0.1):
    """Step until at_target (or t_max), checking every limit at every step; return the time."""
    cfg = drone.config
    start = drone.state.position.copy()
    goal = drone.target.copy()
    total = np.linalg.norm(goal - start)
    axis = (goal - start) / total if total > 0 else np.zeros(3)
    reached_once = False
    t = 0.0
    while t < t_max:
        before = drone.state.copy()
        s = drone.step(dt)
        t += dt
        # Position integrates the velocity (no teleporting past the velocity checks).
        assert np.allclose(s.position - before.position, s.velocity * dt, atol=1e-12)
        horizontal = math.hypot(s.velocity[0], s.velocity[1])
        assert horizontal <= cfg.max_speed + EPS, "horizontal speed %g" % horizontal
        assert abs(s.velocity[2]) <= cfg.max_vertical_speed + EPS, "vertical speed %g" % s.velocity[2]
        accel = np.linalg.norm(s.velocity - before.velocity) / dt
        assert accel <= cfg.max_accel + 1e-6, "acceleration %g" % accel
        yaw_rate = abs(wrap_angle(s.yaw - before.yaw)) / dt
        assert yaw_rate <= cfg.max_yaw_rate + 1e-6, "yaw rate %g" % yaw_rate
        assert -math.pi <= s.yaw < math.pi
        gimbal_rate = abs(s.gimbal_pitch - before.gimbal_pitch) / dt
        assert gimbal_rate <= cfg.max_gimbal_rate + 1e-6, "gimbal rate %g" % gimbal_rate
        assert cfg.gimbal_min - EPS <= s.gimbal_pitch <= cfg.gimbal_max + EPS
        # No overshoot: never further along the line than the target (plus tolerance), never
        # leaving the tolerance ball once inside it.
        progress = float(np.dot(s.position - start, axis))
        assert progress <= total + tolerance, "overshoot %g m" % (progress - total)
        inside = np.linalg.norm(s.position - goal) <= tolerance
        assert inside or not reached_once, "left the tolerance ball after reaching it"
        reached_once = reached_once or inside
        if drone.at_target(tolerance):
            return t
    raise AssertionError("target not reached within %.1f s (%.3f m left)"
                         % (t_max, drone.distance_to_target()))


GOALS = [
    # name, start, target, yaw, gimbal
    ("horizontal", (0, 0, 2), (10, 0, 2), None, None),
    ("vertical_up", (0, 0, 0.5), (0, 0, 5), None, None),
    ("vertical_down", (1, 1, 6), (1, 1, 1), None, None),
    ("diagonal_3d", (0, 0, 1), (6, -8, 4), 2.0, 1.2),
    ("short_hop", (0, 0, 2), (0.05, 0.02, 2.01), None, None),
    ("yaw_only", (3, 3, 2), (3, 3, 2), -2.8, None),
    ("gimbal_only", (3, 3, 2), (3, 3, 2), None, -0.4),
]


@pytest.mark.parametrize("dt", [0.01, 0.05])
@pytest.mark.parametrize("name,start,target,yaw,gimbal", GOALS, ids=[g[0] for g in GOALS])
def test_reaches_goal_within_limits_and_time(dt, name, start, target, yaw, gimbal):
    drone = make_drone(start, yaw=0.5, gimbal=0.3)
    drone.set_target(np.array(target, float), yaw=yaw, gimbal_pitch=gimbal)
    cfg = drone.config
    d = np.linalg.norm(np.subtract(target, start))
    d_h, d_z = math.hypot(target[0] - start[0], target[1] - start[1]), abs(target[2] - start[2])
    # Bound: straight line at the binding limit plus accelerating and braking, plus the turns.
    line_time = max(d_h / cfg.max_speed, d_z / cfg.max_vertical_speed)
    bound = (line_time + 2 * cfg.max_speed / cfg.max_accel + 2 * dt
             + (abs(wrap_angle(yaw - 0.5)) / cfg.max_yaw_rate if yaw is not None else 0)
             + (abs(gimbal - 0.3) / cfg.max_gimbal_rate if gimbal is not None else 0))
    t = fly(drone, dt, bound)
    s = drone.state
    assert np.linalg.norm(s.position - target) <= 0.1
    assert s.speed < 0.05
    if yaw is not None:
        assert abs(wrap_angle(s.yaw - yaw)) <= cfg.yaw_tolerance
    else:
        assert s.yaw == pytest.approx(0.5)
    if gimbal is not None:
        assert abs(s.gimbal_pitch - gimbal) <= cfg.yaw_tolerance
    if d > 1.0:
        # Uses its speed: no slower than half the ideal trapezoid.
        assert t <= 2.0 * (line_time + cfg.max_speed / cfg.max_accel) + 0.5


@pytest.mark.parametrize("dt", [0.01, 0.05])
def test_stops_on_target_exactly_and_stays(dt):
    drone = make_drone((0, 0, 2))
    drone.set_target([7.3, 2.1, 3.4])
    fly(drone, dt, 30.0, tolerance=1e-6)
    for _ in range(200):
        drone.step(dt)
    assert np.allclose(drone.state.position, [7.3, 2.1, 3.4], atol=1e-9)
    assert drone.state.speed == 0.0


@pytest.mark.parametrize("dt", [0.01, 0.05])
def test_speed_argument_limits_speed(dt):
    drone = make_drone((0, 0, 2))
    drone.set_target([20, 0, 2], speed=0.7)
    peak = 0.0
    while not drone.at_target():
        drone.step(dt)
        peak = max(peak, drone.state.speed)
    assert peak == pytest.approx(0.7, abs=1e-9)


def test_speed_above_max_is_clamped():
    drone = make_drone((0, 0, 2))
    drone.set_target([50, 0, 2], speed=10.0)
    for _ in range(1000):
        drone.step(0.01)
    assert drone.state.speed == pytest.approx(2.0, abs=1e-9)


def test_diagonal_keeps_straight_line_under_vertical_limit():
    # Vertical limit binds: the whole vector is scaled, so the path stays on the line.
    drone = make_drone((0, 0, 1))
    target = np.array([2.0, 0.0, 5.0])
    drone.set_target(target)
    axis = target - [0, 0, 1]
    axis /= np.linalg.norm(axis)
    while not drone.at_target():
        drone.step(0.02)
        off = drone.state.position - [0, 0, 1]
        assert np.linalg.norm(off - np.dot(off, axis) * axis) < 1e-9
        assert abs(drone.state.velocity[2]) <= 1.0 + EPS


def test_yaw_turns_the_short_way_across_pi():
    drone = make_drone(yaw=3.0)
    drone.set_target(drone.state.position, yaw=-3.0)   # 0.28 rad through +pi, not 6 rad back
    drone.step(0.01)
    assert drone.state.yaw_rate > 0
    t = fly(drone, 0.01, 5.0)
    assert t < 0.5
    assert abs(wrap_angle(drone.state.yaw + 3.0)) <= 0.1


def test_gimbal_target_clamped_to_limits():
    drone = make_drone(gimbal=0.0)
    drone.set_target(drone.state.position, gimbal_pitch=3.0)
    for _ in range(400):
        drone.step(0.01)
    assert drone.state.gimbal_pitch == pytest.approx(math.pi / 2)
    drone.set_target(drone.state.position, gimbal_pitch=-2.0)
    for _ in range(400):
        drone.step(0.01)
    assert drone.state.gimbal_pitch == pytest.approx(-0.5)


def test_at_target_requires_position_speed_and_yaw():
    drone = make_drone((0, 0, 2), yaw=0.0)
    drone.set_target([0, 0, 2], yaw=1.0)
    assert not drone.at_target()             # position fine, yaw not
    drone.state.yaw = 0.95
    assert drone.at_target()
    drone.state.velocity[:] = [0.1, 0, 0]
    assert not drone.at_target()             # moving
    drone.state.velocity[:] = 0
    drone.set_target([0.5, 0, 2], yaw=0.95)
    assert not drone.at_target()
    assert drone.at_target(0.6)
    assert drone.distance_to_target() == pytest.approx(0.5)


@pytest.mark.parametrize("dt", [0.01, 0.05])
def test_hold_brakes_at_max_decel_and_hovers(dt):
    drone = make_drone((0, 0, 2))
    drone.set_target([30, 0, 2])
    for _ in range(int(3.0 / dt)):
        drone.step(dt)
    v0 = drone.state.speed
    assert v0 == pytest.approx(2.0)
    p0 = drone.state.position.copy()
    drone.hold()
    steps = 0
    while drone.state.speed > 0:
        before = drone.state.velocity.copy()
        drone.step(dt)
        assert np.linalg.norm(drone.state.velocity - before) <= drone.config.max_accel * dt + EPS
        steps += 1
        assert steps < 1000
    # As fast as the limit allows: v0 / a seconds, to one step.
    assert steps * dt == pytest.approx(v0 / drone.config.max_accel, abs=dt + EPS)
    stop = drone.state.position.copy()
    assert np.linalg.norm(stop - p0) <= v0 ** 2 / (2 * drone.config.max_accel) + v0 * dt + EPS
    for _ in range(100):
        drone.step(dt)
    assert np.allclose(drone.state.position, stop)
    assert drone.at_target()


def test_emergency_stop_zeroes_velocity_at_once():
    drone = make_drone((0, 0, 2))
    drone.set_target([30, 0, 2], yaw=2.0)
    for _ in range(200):
        drone.step(0.01)
    assert drone.state.speed > 1.0
    drone.emergency_stop()
    assert drone.state.speed == 0.0
    p = drone.state.position.copy()
    for _ in range(50):
        drone.step(0.01)
    assert np.array_equal(drone.state.position, p)


def test_landed_cleared_when_climbing():
    drone = make_drone((0, 0, 0), landed=True)
    for _ in range(10):
        drone.step(0.01)
    assert drone.state.landed                 # no target: stays on the ground
    drone.set_target([0, 0, 1.5])
    drone.step(0.01)
    assert not drone.state.landed
    assert drone.state.position[2] > 0


def test_deterministic():
    def run():
        drone = make_drone((0, 0, 1), yaw=1.0)
        drone.set_target([4, 3, 2], yaw=-2.0, gimbal_pitch=1.0, speed=1.5)
        out = []
        for _ in range(500):
            s = drone.step(0.02)
            out.append(np.r_[s.position, s.velocity, s.yaw, s.gimbal_pitch])
        return np.array(out)
    assert np.array_equal(run(), run())


def test_braking_speed_profile():
    a, dt = 2.0, 0.01
    # Tends to sqrt(2 a d) for small steps; one step to the target when very close.
    assert braking_speed(4.0, a, dt) == pytest.approx(math.sqrt(2 * a * 4.0), rel=0.01)
    assert braking_speed(1e-5, a, dt) == pytest.approx(1e-5 / dt)
    assert braking_speed(0.0, a, dt) == 0.0
    d = np.linspace(0, 3, 3001)
    v = np.array([braking_speed(x, a, 0.05) for x in d])
    assert np.all(np.diff(v) >= 0)


def test_rejects_bad_targets_and_dt():
    drone = make_drone()
    with pytest.raises(ValueError):
        drone.set_target([np.nan, 0, 1])
    with pytest.raises(ValueError):
        drone.set_target([0, 0, 1], speed=0.0)
    with pytest.raises(ValueError):
        drone.step(0.0)


BAD_CONFIGS = [
    ("radius", 0.0), ("radius", -1.0), ("max_speed", 0.0), ("max_speed", float("nan")),
    ("max_vertical_speed", -0.5), ("max_accel", 0.0), ("max_yaw_rate", 0.0),
    ("max_gimbal_rate", -1.0), ("gimbal_min", -2.0), ("gimbal_max", 2.0), ("gimbal_max", -0.6),
    ("default_tolerance", 0.0), ("yaw_tolerance", 4.0), ("takeoff_altitude", 0.1),
    ("home_x", float("inf")), ("home_y", "north"), ("home_yaw", 4.0),
    ("goal_timeout_factor", 0.5), ("goal_timeout_min", 0.0),
]


@pytest.mark.parametrize("param,value", BAD_CONFIGS)
def test_invalid_config_names_parameter(param, value):
    with pytest.raises(ConfigError) as err:
        DroneConfig(**{param: value}).validate()
    assert err.value.param == param
    assert param in str(err.value)
    with pytest.raises(ConfigError):
        KinematicDrone(DroneConfig(**{param: value}), DroneState(np.zeros(3)))


def test_from_dict_and_unknown_key():
    cfg = DroneConfig.from_dict({"max_speed": 3.0, "home_x": 2.0})
    assert cfg.max_speed == 3.0 and cfg.home_x == 2.0 and cfg.radius == 0.3
    with pytest.raises(ConfigError) as err:
        DroneConfig.from_dict({"max_sped": 3.0})
    assert err.value.param == "max_sped"
    with pytest.raises(ConfigError) as err:
        DroneConfig.from_dict({"max_speed": -3.0})
    assert err.value.param == "max_speed"


def test_yaml_lists_every_key_with_its_default():
    with open(CONFIG_YAML) as f:
        text = f.read()
    values = yaml.safe_load(text)
    defaults = dataclasses.asdict(DroneConfig())
    # rosparam cannot hold null: keys whose default is None are documented as comments.
    unset = {k for k, v in defaults.items() if v is None}
    assert set(values) == set(defaults) - unset
    for key in unset:
        assert "# %s:" % key in text, "undocumented optional key " + key
    for key, value in values.items():
        assert value == pytest.approx(defaults[key]), key
    for line in text.splitlines():
        if line and not line.startswith("#"):
            assert "# (" in line, "undocumented key line: " + line
    DroneConfig.from_dict(values)
