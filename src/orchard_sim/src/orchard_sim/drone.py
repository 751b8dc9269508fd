"""Kinematic quadrotor: a point with a collision sphere, a yaw and a camera gimbal.

It stands in for hector_quadrotor's pose controller that the paper drove (section 4.2): a target
pose goes in, a smooth, limit-respecting trajectory comes out. There is no dynamics model, only
limits: horizontal and vertical speed, acceleration (norm of the velocity change), yaw rate and
gimbal rate. Everything is deterministic: the same calls with the same ``dt`` give the same states.

Conventions: map frame (x east, y north, z up); ``position`` is the ``base_link`` origin, which sits
on the ground (``z = ground_z``) when landed, and the centre of the collision sphere of ``radius``.
Yaw is about z, 0 = facing +x, kept in [-pi, pi). Gimbal pitch is positive looking down (pi/2 =
straight down, 0 = horizontal).

Integration is semi-implicit Euler: ``step(dt)`` first updates the velocity, then moves the
position by ``velocity * dt``. The braking profile is the exact discrete one for that scheme, so a
straight-line approach stops on the target without overshoot at any ``dt``.
"""
import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from orchard_plumbing.params import ConfigError, check_range, dataclass_from_dict

HALF_PI = math.pi / 2.0

# Speed below which the drone counts as stopped (m/s), for at_target().
STOPPED_SPEED = 0.05


def wrap_angle(angle):
    """Wrap an angle (rad) to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class DroneConfig:
    """Limits and defaults of the kinematic drone (config/drone.yaml documents each key)."""
    radius: float = 0.3                  # collision sphere radius (m)
    max_speed: float = 2.0               # horizontal speed limit (m/s)
    max_vertical_speed: float = 1.0      # vertical speed limit (m/s)
    max_accel: float = 2.0               # limit on |dv/dt|, all axes together (m/s^2)
    max_yaw_rate: float = 1.5            # (rad/s)
    max_gimbal_rate: float = 1.0         # (rad/s)
    gimbal_min: float = -0.5             # lowest gimbal pitch, negative = looking up (rad)
    gimbal_max: float = HALF_PI          # highest gimbal pitch, pi/2 = straight down (rad)
    default_tolerance: float = 0.1       # goal position tolerance when a goal gives none (m)
    yaw_tolerance: float = 0.1           # yaw (and gimbal) tolerance of a goal (rad)
    takeoff_altitude: float = 1.5        # takeoff height above the ground (m)
    home_x: Optional[float] = None       # start position (m, map); None = chosen by the simulator
    home_y: Optional[float] = None
    home_yaw: float = 0.0                # start yaw (rad)
    goal_timeout_factor: float = 3.0     # goal timeout = factor * nominal goal time ...
    goal_timeout_min: float = 10.0       # ... but at least this (s)

    def validate(self):
        """Raise ConfigError naming the first bad field and its allowed range; return self."""
        check_range("radius", self.radius, 0.0, 5.0, low_open=True)
        check_range("max_speed", self.max_speed, 0.0, 20.0, low_open=True)
        check_range("max_vertical_speed", self.max_vertical_speed, 0.0, 10.0, low_open=True)
        check_range("max_accel", self.max_accel, 0.0, 20.0, low_open=True)
        check_range("max_yaw_rate", self.max_yaw_rate, 0.0, 10.0, low_open=True)
        check_range("max_gimbal_rate", self.max_gimbal_rate, 0.0, 10.0, low_open=True)
        check_range("gimbal_min", self.gimbal_min, -HALF_PI, HALF_PI)
        check_range("gimbal_max", self.gimbal_max, -HALF_PI, HALF_PI)
        if self.gimbal_max <= self.gimbal_min:
            raise ConfigError("gimbal_max", self.gimbal_max,
                              "(gimbal_min = %g, %g]" % (self.gimbal_min, HALF_PI))
        check_range("default_tolerance", self.default_tolerance, 0.0, 5.0, low_open=True)
        check_range("yaw_tolerance", self.yaw_tolerance, 0.0, math.pi, low_open=True)
        # The takeoff goal must clear the ground by the collision radius, or it would be refused.
        check_range("takeoff_altitude", self.takeoff_altitude, self.radius, 100.0)
        for name in ("home_x", "home_y"):
            if getattr(self, name) is not None:
                check_range(name, getattr(self, name))
        check_range("home_yaw", self.home_yaw, -math.pi, math.pi)
        check_range("goal_timeout_factor", self.goal_timeout_factor, 1.0, 100.0)
        check_range("goal_timeout_min", self.goal_timeout_min, 0.0, 3600.0, low_open=True)
        return self

    @classmethod
    def from_dict(cls, values, prefix=""):
        """Build from a parameter dict (unknown keys refused by name) and validate."""
        return dataclass_from_dict(cls, dict(values), prefix).validate()


@dataclass
class DroneState:
    """Kinematic state, map frame."""
    position: np.ndarray                                                 # (3,) m
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))    # (3,) m/s
    yaw: float = 0.0                                                     # rad, [-pi, pi)
    yaw_rate: float = 0.0                                                # rad/s
    gimbal_pitch: float = 0.0                                            # rad, + = down
    landed: bool = True

    def __post_init__(self):
        # Own float copies, so a caller's array never aliases the state.
        self.position = np.array(self.position, dtype=float).reshape(3)
        self.velocity = np.array(self.velocity, dtype=float).reshape(3)
        self.yaw = wrap_angle(float(self.yaw))

    def copy(self):
        return DroneState(self.position.copy(), self.velocity.copy(), self.yaw, self.yaw_rate,
                          self.gimbal_pitch, self.landed)

    @property
    def speed(self):
        return float(np.linalg.norm(self.velocity))


def braking_speed(distance, accel, dt):
    """Largest speed for this step from which the drone still stops within ``distance``.

    Exact for semi-implicit Euler: moving v*dt now, then (v - a dt)*dt, (v - 2a dt)*dt, ... covers
    a dt^2 * S(u), u = v / (a dt), S(u) = (n+1) u - n (n+1) / 2, n = floor(u). S is continuous and
    increasing, so it is inverted piecewise. Converges to sqrt(2 a d) as dt -> 0; for d < a dt^2
    it is d / dt (land on the target in one step).
    """
    if distance <= 0.0:
        return 0.0
    big_d = distance / (accel * dt * dt)
    n = int(math.floor((math.sqrt(8.0 * big_d + 1.0) - 1.0) / 2.0))
    # Guard the float floor: n is the largest integer with n (n+1) / 2 <= D.
    while (n + 1) * (n + 2) / 2.0 <= big_d:
        n += 1
    while n > 0 and n * (n + 1) / 2.0 > big_d:
        n -= 1
    u = (big_d + n * (n + 1) / 2.0) / (n + 1)
    return u * accel * dt


class KinematicDrone:
    """Target-following kinematic quadrotor; see the module docstring for frames and limits."""

    def __init__(self, config, state):
        self.config = config.validate()
        self.state = state
        self.target = state.position.copy()          # position target (m)
        self.target_yaw = None                       # None = keep the current yaw
        self.target_speed = config.max_speed         # commanded speed along the path (m/s)
        self.target_gimbal = self._clamp_gimbal(state.gimbal_pitch)
        self._braking = False                        # hold(): decelerate, then hover

    # ----------------------------------------------------------------------------------- commands
    def set_target(self, position, yaw=None, speed=None, gimbal_pitch=None):
        """Fly to ``position`` (3,), turning to ``yaw`` (None = keep), at ``speed`` (None = max).

        ``speed`` is clamped to (0, max_speed]; the horizontal and vertical limits still apply on
        top of it. ``gimbal_pitch`` None (or NaN) keeps the gimbal target; it is clamped to the
        gimbal limits.
        """
        position = np.array(position, dtype=float).reshape(3)
        if not np.all(np.isfinite(position)):
            raise ValueError("target position must be finite, got %s" % position)
        if yaw is not None and not math.isfinite(yaw):
            raise ValueError("target yaw must be finite or None, got %r" % yaw)
        if speed is None:
            speed = self.config.max_speed
        if not (math.isfinite(speed) and speed > 0.0):
            raise ValueError("target speed must be finite and > 0, got %r" % speed)
        self.target = position
        self.target_yaw = None if yaw is None else wrap_angle(float(yaw))
        self.target_speed = min(float(speed), self.config.max_speed)
        if gimbal_pitch is not None and math.isfinite(gimbal_pitch):
            self.target_gimbal = self._clamp_gimbal(gimbal_pitch)
        self._braking = False

    def hold(self):
        """Brake at the acceleration limit along a straight line, then hover where it stopped."""
        self._braking = True
        self.target_yaw = None
        self.target_gimbal = self.state.gimbal_pitch
        self.state.yaw_rate = 0.0

    def emergency_stop(self):
        """Zero the velocity at once (collision) and hover at the current position."""
        self.state.velocity[:] = 0.0
        self.state.yaw_rate = 0.0
        self.target = self.state.position.copy()
        self.target_yaw = None
        self.target_gimbal = self.state.gimbal_pitch
        self._braking = False

    def set_position(self, position, landed=None):
        """Place the drone (e.g. snap onto the ground after landing); velocity zero, hover there."""
        self.state.position = np.array(position, dtype=float).reshape(3)
        self.state.velocity[:] = 0.0
        self.target = self.state.position.copy()
        self._braking = False
        if landed is not None:
            self.state.landed = bool(landed)

    # -------------------------------------------------------------------------------- integration
    def step(self, dt):
        """Advance the drone by ``dt`` seconds; return its state."""
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError("dt must be finite and > 0, got %r" % dt)
        cfg = self.config
        s = self.state

        desired = np.zeros(3) if self._braking else self._desired_velocity(dt)
        # Acceleration limit: the velocity change per step is at most max_accel * dt in norm. The
        # new velocity lies between the old one and the desired one, so it stays inside the
        # (convex) speed limits whenever both do.
        dv = desired - s.velocity
        dv_norm = float(np.linalg.norm(dv))
        max_dv = cfg.max_accel * dt
        if dv_norm > max_dv:
            dv *= max_dv / dv_norm
        s.velocity = s.velocity + dv
        s.position = s.position + s.velocity * dt

        if self._braking and not np.any(s.velocity):
            # Stopped: hover here.
            self._braking = False
            self.target = s.position.copy()

        self._step_yaw(dt)
        self._step_gimbal(dt)

        # Any motion lifts a landed drone off the ground; landing goals set landed again.
        if s.landed and np.any(s.velocity):
            s.landed = False
        return s

    def _desired_velocity(self, dt):
        cfg = self.config
        offset = self.target - self.state.position
        distance = float(np.linalg.norm(offset))
        if distance == 0.0:
            return np.zeros(3)
        direction = offset / distance
        speed = min(self.target_speed, braking_speed(distance, cfg.max_accel, dt))
        desired = direction * speed
        # Horizontal and vertical limits separately; scale the whole vector to keep the direction
        # (the drone flies the straight line to the target).
        scale = 1.0
        horizontal = math.hypot(desired[0], desired[1])
        if horizontal > cfg.max_speed:
            scale = min(scale, cfg.max_speed / horizontal)
        if abs(desired[2]) > cfg.max_vertical_speed:
            scale = min(scale, cfg.max_vertical_speed / abs(desired[2]))
        return desired * scale

    def _step_yaw(self, dt):
        s = self.state
        if self.target_yaw is None:
            s.yaw_rate = 0.0
            return
        error = wrap_angle(self.target_yaw - s.yaw)   # shortest way round
        limit = self.config.max_yaw_rate * dt
        turn = max(-limit, min(limit, error))
        s.yaw = wrap_angle(s.yaw + turn)
        s.yaw_rate = turn / dt

    def _step_gimbal(self, dt):
        s = self.state
        limit = self.config.max_gimbal_rate * dt
        move = max(-limit, min(limit, self.target_gimbal - s.gimbal_pitch))
        s.gimbal_pitch = self._clamp_gimbal(s.gimbal_pitch + move)

    def _clamp_gimbal(self, pitch):
        return max(self.config.gimbal_min, min(self.config.gimbal_max, float(pitch)))

    # ---------------------------------------------------------------------------------- queries
    def distance_to_target(self):
        """Straight-line distance from the position to the position target (m)."""
        return float(np.linalg.norm(self.target - self.state.position))

    def yaw_error(self):
        """|shortest angle| to the yaw target (rad); 0 when no yaw was asked."""
        if self.target_yaw is None:
            return 0.0
        return abs(wrap_angle(self.target_yaw - self.state.yaw))

    def gimbal_error(self):
        return abs(self.target_gimbal - self.state.gimbal_pitch)

    def at_target(self, tolerance=None):
        """Within ``tolerance`` (m; None = default_tolerance) of the target, stopped (< 0.05 m/s),
        and within yaw_tolerance of the yaw and gimbal targets."""
        if tolerance is None:
            tolerance = self.config.default_tolerance
        return (not self._braking
                and self.distance_to_target() <= tolerance
                and self.state.speed < STOPPED_SPEED
                and self.yaw_error() <= self.config.yaw_tolerance
                and self.gimbal_error() <= self.config.yaw_tolerance)
