"""Life cycle of a fly-to goal (the ``/drone/fly_to`` action), free of ROS.

The action server only converts messages: ``FlyToGoal`` in, ``GoalTracker.start`` to accept or
reject, ``GoalTracker.update`` once per simulation step for the status, ``feedback()`` for the
distance remaining, ``preempt()`` on a cancel. Statuses follow actionlib's terminal states.

A goal ends SUCCEEDED when the drone is within the goal's tolerance of the target, stopped, and
within yaw_tolerance of its yaw and gimbal targets; ABORTED on a collision or a timeout; PREEMPTED
on preempt() or when a new goal replaces it.
"""
import math
from dataclasses import dataclass

import numpy as np

from .drone import wrap_angle

IDLE = "IDLE"            # no goal (before the first one, and after a terminal status was returned)
ACTIVE = "ACTIVE"
SUCCEEDED = "SUCCEEDED"
ABORTED = "ABORTED"
PREEMPTED = "PREEMPTED"
TERMINAL = (SUCCEEDED, ABORTED, PREEMPTED)


@dataclass
class FlyToGoal:
    """Target pose and how to fly there (map frame, m, rad, m/s)."""
    x: float
    y: float
    z: float
    yaw: float
    speed: float = 0.0                 # <= max_speed; 0 = the drone's max_speed (unset ROS field)
    tolerance: float = 0.0             # position tolerance (m); 0 = the drone's default_tolerance
    gimbal_pitch: float = float("nan")  # NaN = keep the current gimbal target
    land: bool = False                 # landing goal: may end on the ground, sets landed


@dataclass
class GoalStatus:
    status: str                        # IDLE, ACTIVE, SUCCEEDED, ABORTED or PREEMPTED
    message: str = ""
    distance: float = 0.0              # distance remaining to the target (m)

    @property
    def done(self):
        return self.status in TERMINAL


# A goal slower than this would not end in any flight's time (1e-6 m/s: 1000 days for 100 m).
MIN_GOAL_SPEED = 0.01   # m/s


def validate_goal(goal, world_bounds_min, world_bounds_max, ground_z_fn, drone_radius,
                  gimbal_limits=None):
    """Return None for a flyable goal, else a message naming the problem.

    A target must lie within the world bounds and its collision sphere above the ground
    (z >= ground + radius); a landing goal may go down to the ground itself (but no higher than
    ground + radius, or it would not be a landing).
    """
    for name in ("x", "y", "z", "yaw", "speed", "tolerance"):
        value = getattr(goal, name)
        if not math.isfinite(value):
            return "goal %s is %r: it must be a finite number" % (name, value)
    if math.isinf(goal.gimbal_pitch):
        return "goal gimbal_pitch is %r: it must be finite, or NaN to keep the gimbal" % goal.gimbal_pitch
    if goal.speed < 0.0:
        return "goal speed %.3g m/s is negative (0 = the drone's maximum)" % goal.speed
    if 0.0 < goal.speed < MIN_GOAL_SPEED:
        return ("goal speed %.3g m/s is below the slowest a goal is flown at (%.3g m/s; 0 = the drone's "
                "maximum)" % (goal.speed, MIN_GOAL_SPEED))
    if goal.tolerance < 0.0:
        return "goal tolerance %.3g m is negative (0 = the drone's default)" % goal.tolerance
    if gimbal_limits is not None and not math.isnan(goal.gimbal_pitch):
        low, high = gimbal_limits
        if not low <= goal.gimbal_pitch <= high:
            return ("goal gimbal_pitch %.3f rad is outside the gimbal limits [%.3f, %.3f] rad"
                    % (goal.gimbal_pitch, low, high))
    target = (goal.x, goal.y, goal.z)
    for axis, value, low, high in zip("xyz", target, world_bounds_min, world_bounds_max):
        if not low <= value <= high:
            return ("goal %s = %.3f m is outside the world bounds [%.3f, %.3f] m"
                    % (axis, value, float(low), float(high)))
    ground = float(ground_z_fn(goal.x, goal.y))
    if goal.land:
        if goal.z < ground - 1e-9 or goal.z > ground + drone_radius:
            return ("landing goal z = %.3f m must lie between the ground (%.3f m) and the ground + "
                    "drone radius (%.3f m)" % (goal.z, ground, ground + drone_radius))
    elif goal.z < ground + drone_radius:
        return ("goal z = %.3f m is below the ground (%.3f m) + drone radius (%.2f m) = %.3f m"
                % (goal.z, ground, drone_radius, ground + drone_radius))
    return None


def takeoff_goal(state, cfg, ground_z=None):
    """Climb straight up to takeoff_altitude above the ground, keeping yaw and gimbal.

    ``ground_z`` None uses the current height, which is the ground when landed.
    """
    base = state.position[2] if ground_z is None else float(ground_z)
    return FlyToGoal(x=float(state.position[0]), y=float(state.position[1]),
                     z=base + cfg.takeoff_altitude, yaw=state.yaw,
                     speed=cfg.max_vertical_speed, tolerance=cfg.default_tolerance)


def land_goal(state, ground_z, speed=0.0):
    """Descend straight down onto the ground at ``ground_z`` (speed 0 = the vertical limit)."""
    return FlyToGoal(x=float(state.position[0]), y=float(state.position[1]), z=float(ground_z),
                     yaw=state.yaw, speed=speed, land=True)


class GoalTracker:
    """One goal at a time for a KinematicDrone; the caller steps the drone, the tracker judges.

    ``bounds`` is ``(bounds_min, bounds_max)``, each (3,) in the map frame.
    """

    def __init__(self, drone, ground_z_fn, bounds):
        self.drone = drone
        self.ground_z_fn = ground_z_fn
        self.bounds_min = np.asarray(bounds[0], dtype=float)
        self.bounds_max = np.asarray(bounds[1], dtype=float)
        self.goal = None              # the active FlyToGoal, or None
        self.tolerance = None         # its resolved tolerance (m)
        self.speed = None             # its resolved speed (m/s)
        self.start_time = None
        self.timeout = None           # limit (s) of the active goal
        self.last_status = GoalStatus(IDLE)
        self._started_landed = False

    @property
    def active(self):
        return self.goal is not None

    @property
    def landing(self):
        """True while a landing goal is active."""
        return self.goal is not None and self.goal.land

    @property
    def ground_contact_allowed(self):
        """True while touching the ground is no collision: landed, taking off, or landing."""
        return self.drone.state.landed or (self.goal is not None
                                           and (self.goal.land or self._started_landed))

    def start(self, goal, now):
        """Accept (and start) or reject ``goal`` at sim time ``now`` (s); return (accepted, message).

        A rejected goal leaves any active goal running; an accepted one preempts it (see
        ``last_status``).
        """
        cfg = self.drone.config
        problem = validate_goal(goal, self.bounds_min, self.bounds_max, self.ground_z_fn,
                                cfg.radius, (cfg.gimbal_min, cfg.gimbal_max))
        if problem is not None:
            return False, problem
        if self.goal is not None:
            self._finish(PREEMPTED, "preempted by a new goal")
        speed = cfg.max_speed if goal.speed == 0.0 else min(goal.speed, cfg.max_speed)
        tolerance = cfg.default_tolerance if goal.tolerance == 0.0 else goal.tolerance
        target = np.array([goal.x, goal.y, goal.z])
        gimbal = None if math.isnan(goal.gimbal_pitch) else goal.gimbal_pitch
        self.timeout = self._timeout(target, goal.yaw, gimbal, speed)
        self.drone.set_target(target, yaw=goal.yaw, speed=speed, gimbal_pitch=gimbal)
        self.goal, self.speed, self.tolerance, self.start_time = goal, speed, tolerance, float(now)
        self._started_landed = self.drone.state.landed
        return True, ("accepted: fly to (%.2f, %.2f, %.2f) yaw %.2f at %.2f m/s, timeout %.1f s"
                      % (goal.x, goal.y, goal.z, wrap_angle(goal.yaw), speed, self.timeout))

    def _timeout(self, target, yaw, gimbal, speed):
        """max(goal_timeout_min, factor * (move time + yaw time + gimbal time))."""
        cfg = self.drone.config
        state = self.drone.state
        offset = target - state.position
        distance = float(np.linalg.norm(offset))
        move = 0.0
        if distance > 0.0:
            direction = offset / distance
            # Speed the limits allow along this line, plus the time lost accelerating and braking.
            along = speed
            horizontal = math.hypot(direction[0], direction[1])
            if horizontal > 0.0:
                along = min(along, cfg.max_speed / horizontal)
            if direction[2] != 0.0:
                along = min(along, cfg.max_vertical_speed / abs(direction[2]))
            move = distance / along + along / cfg.max_accel
        turn = abs(wrap_angle(yaw - state.yaw)) / cfg.max_yaw_rate
        tilt = 0.0 if gimbal is None else abs(gimbal - state.gimbal_pitch) / cfg.max_gimbal_rate
        return max(cfg.goal_timeout_min, cfg.goal_timeout_factor * (move + turn + tilt))

    def update(self, now, collision=None):
        """Status of the goal at sim time ``now``, after the drone was stepped to ``now``.

        ``collision`` is None or what was hit ("tree 3 trunk"): the drone stops at once and the
        goal aborts. A terminal status is returned once; later calls return IDLE until a new goal.
        """
        if self.goal is None:
            if collision:
                self.drone.emergency_stop()
            return GoalStatus(IDLE)
        distance = self.drone.distance_to_target()
        elapsed = float(now) - self.start_time
        if collision:
            self.drone.emergency_stop()
            what = collision if collision.startswith("collision") else "collision with " + collision
            return self._finish(ABORTED, what)
        if self.drone.at_target(self.tolerance):
            if self.goal.land:
                # Sit on the ground exactly (the approach ends within tolerance of it).
                x, y = self.drone.state.position[0], self.drone.state.position[1]
                self.drone.set_position([x, y, float(self.ground_z_fn(x, y))], landed=True)
            return self._finish(SUCCEEDED, "reached target within %.2f m" % self.tolerance, distance)
        if elapsed > self.timeout:
            self.drone.hold()
            return self._finish(ABORTED, "timeout after %.1f s (limit %.1f s, %.2f m from target)"
                                % (elapsed, self.timeout, distance), distance)
        return GoalStatus(ACTIVE, "", distance)

    def preempt(self):
        """Cancel the active goal: the drone brakes and hovers. Returns the PREEMPTED status
        (IDLE when no goal was active)."""
        if self.goal is None:
            return GoalStatus(IDLE)
        self.drone.hold()
        return self._finish(PREEMPTED, "preempted", self.drone.distance_to_target())

    def feedback(self):
        """Distance remaining to the active goal's target (m); 0 when idle."""
        return self.drone.distance_to_target() if self.goal is not None else 0.0

    def _finish(self, status, message, distance=None):
        if distance is None:
            distance = self.drone.distance_to_target()
        self.last_status = GoalStatus(status, message, distance)
        self.goal = None
        self._started_landed = False
        return self.last_status
