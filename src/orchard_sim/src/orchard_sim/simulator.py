"""The simulator loop without ROS: world, drone, fly-to goals, collisions and the D435i schedule.

Time advances event by event: the next physics tick or the next camera frame, whichever comes
first, so frames are stamped exactly at k / fps and a frame that is due is always rendered before
time moves on (a slow render slows sim time down; it never skips a frame).
"""
import math
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from orchard_plumbing.camera import PinholeCamera
from orchard_plumbing.transforms import invert

from .camera_model import (T_base_camera_link, T_link_color_optical, T_link_depth_optical,
                           T_map_base)
from .collision import CollisionChecker
from orchard_plumbing.params import ConfigError
from .depth_noise import apply_depth_noise, coloured_cloud
from .lens_distortion import LensDistortion
from .drone import DroneState, KinematicDrone
from .frame_truth import TreeVertexIndex, tree_boxes
from .goal import ACTIVE, IDLE, PREEMPTED, GoalStatus, GoalTracker, land_goal, takeoff_goal
from .lighting import lighting_for_day
from .mesh import build_mesh
from .raster import make_renderer

_EPS = 1e-9

# What a frame can carry; render_frame renders only what the asked streams need.
STREAMS = ("color", "aligned_depth", "depth", "cloud", "truth")


@dataclass
class CameraFrame:
    """Everything the D435i delivers at one instant, plus the simulator's truth for it."""
    stamp: float
    T_map_base: np.ndarray
    gimbal_pitch: float
    T_map_color_optical: np.ndarray
    T_map_depth_optical: np.ndarray
    # Each stream is None when it was not asked for (render_frame's ``streams``).
    color: Optional[np.ndarray]          # (Hc, Wc, 3) uint8 RGB
    aligned_depth: Optional[np.ndarray]  # (Hc, Wc) float32 m, 0 = invalid (depth seen from the colour camera)
    depth: Optional[np.ndarray]          # (Hd, Wd) float32 m, 0 = invalid
    cloud_xyz: Optional[np.ndarray]      # (Hd, Wd, 3) float32, depth optical frame, NaN = invalid
    cloud_rgb: Optional[np.ndarray]      # (Hd, Wd, 3) uint8
    cloud_points: Optional[np.ndarray]   # (Hd, Wd, 4) float32: the same as PointCloud2 x y z rgb points
    truth: Optional[list]                # frame_truth.TreeBox for the colour image
    render_time: float = 0.0             # wall seconds spent rendering this frame
    index: int = 0                       # k of the frame's stamp k / fps


@dataclass
class Collision:
    stamp: float
    position: np.ndarray
    what: str
    count: int


@dataclass
class StepResult:
    time: float
    frames: List[CameraFrame] = field(default_factory=list)
    collision: Optional[Collision] = None
    odom_due: bool = False
    clock_due: bool = False     # /clock: at clock_rate, and with every frame, odometry or collision


def default_home(world, offset=2.0):
    """Take-off spot: on the ground, `offset` m before the first tree, in the lane before row 0."""
    cfg = world.config
    a = math.radians(cfg.row_angle)
    along = np.array([math.cos(a), math.sin(a)])
    across = np.array([-math.sin(a), math.cos(a)])
    origin = np.array([cfg.origin_x, cfg.origin_y])
    xy = origin - offset * along - 0.5 * cfg.row_spacing * across
    return float(xy[0]), float(xy[1]), a


class Simulator:
    """World + kinematic drone + simulated D435i, stepped by `step()`."""

    def __init__(self, world, drone_cfg, camera_cfg, sim_cfg, lighting=None, log=None, progress=None):
        """log: called with a line when the renderer falls back to ray casting. progress: called
        with a line as each part is built (a large orchard takes minutes)."""
        import time as _time
        self._wall = _time.perf_counter
        progress = progress or (lambda line: None)
        self.world = world
        self.drone_cfg = drone_cfg
        self.camera_cfg = camera_cfg
        self.sim_cfg = sim_cfg
        self.lighting = lighting or lighting_for_day(world.config.day)
        t = self._wall()
        self.mesh = build_mesh(world)
        progress("mesh: %d triangles in %.1f s; building the renderer" % (self.mesh.n_triangles, self._wall() - t))
        t = self._wall()
        seed = world.config.seed if sim_cfg.noise_seed < 0 else sim_cfg.noise_seed
        self.renderer = make_renderer(self.mesh, self.lighting, backend=sim_cfg.renderer, log=log, seed=seed)
        progress("renderer built in %.1f s" % (self._wall() - t))
        self.tree_index = TreeVertexIndex(self.mesh)
        self.collision_checker = CollisionChecker(world)
        self._noise_seed = seed if camera_cfg.noise.seed < 0 else camera_cfg.noise.seed
        self.streams = set(STREAMS)    # what step() renders (sim_node narrows it to the subscribed)

        hx, hy, hyaw = default_home(world)
        if drone_cfg.home_x is not None:
            hx = drone_cfg.home_x
        if drone_cfg.home_y is not None:
            hy = drone_cfg.home_y
        if drone_cfg.home_x is not None or drone_cfg.home_y is not None:
            hyaw = drone_cfg.home_yaw
        self.home = np.array([hx, hy, float(world.ground_z(hx, hy))])
        state = DroneState(position=self.home.copy(), velocity=np.zeros(3), yaw=hyaw, yaw_rate=0.0,
                           gimbal_pitch=0.0, landed=True)
        self.drone = KinematicDrone(drone_cfg, state)
        self.goals = GoalTracker(self.drone, world.ground_z, (world.bounds_min, world.bounds_max))
        self.goal_seq = 0                       # increments with every accepted goal
        self.goal_status = GoalStatus(IDLE)     # status of goal number goal_seq

        d, c = camera_cfg.depth, camera_cfg.color
        if c.fps != d.fps:
            raise ConfigError("camera/color/fps", c.fps,
                              "equal to camera/depth/fps (%g): both streams are rendered together" % d.fps)
        self.depth_intr = PinholeCamera.from_fov(d.width, d.height, d.hfov_deg, d.vfov_deg)
        self.color_intr = PinholeCamera.from_fov(c.width, c.height, c.hfov_deg, c.vfov_deg)
        self.color_lens = LensDistortion.for_coeffs(self.color_intr, camera_cfg.color_distortion)
        self.camera_enabled = sim_cfg.camera_enabled

        self.time = 0.0
        self._physics_period = 1.0 / sim_cfg.physics_rate
        self._odom_period = 1.0 / sim_cfg.odom_rate
        self._clock_period = 1.0 / sim_cfg.clock_rate
        self._next_clock = 0.0
        self._frame_period = 1.0 / d.fps
        self._next_physics = self._physics_period
        self._next_odom = 0.0
        self._next_frame = 0.0
        self.collisions = 0
        self.frames_rendered = 0
        self.path_length = 0.0

    # --- goals -------------------------------------------------------------------------------
    def start_goal(self, goal):
        """Start a FlyToGoal; returns (accepted, message, goal number). A goal with yaw None
        keeps the current yaw."""
        if goal.yaw is None:
            goal.yaw = self.drone.state.yaw
        accepted, message = self.goals.start(goal, self.time)
        if accepted:
            self.goal_seq += 1
            self.goal_status = GoalStatus(ACTIVE, message, self.goals.feedback())
        return accepted, message, self.goal_seq

    def start_takeoff(self):
        return self.start_goal(takeoff_goal(self.drone.state, self.drone_cfg))

    def start_landing(self):
        p = self.drone.state.position
        return self.start_goal(land_goal(self.drone.state, float(self.world.ground_z(p[0], p[1]))))

    def preempt_goal(self, seq):
        """Cancel goal number ``seq`` if it is still the active one."""
        if seq == self.goal_seq and self.goals.active:
            self.goal_status = self.goals.preempt()

    def status_of(self, seq):
        """Status of goal number ``seq``: a later goal preempted it."""
        if seq != self.goal_seq:
            return GoalStatus(PREEMPTED, "preempted by a new goal")
        return self.goal_status

    def set_camera_enabled(self, enabled):
        """Start or stop the streams; frames resume on the next k / fps after now."""
        if enabled and not self.camera_enabled:
            # k / fps rounds below the accumulated clock by a few ns after an hour: never before now.
            self._next_frame = max(self.time,
                                   math.ceil(self.time / self._frame_period - 1e-6) * self._frame_period)
        self.camera_enabled = bool(enabled)

    # --- stepping ----------------------------------------------------------------------------
    def step(self):
        """Advance to the next event; returns what happened at it."""
        t_next = min(self._next_physics, self._next_odom)
        if self.camera_enabled:
            t_next = min(t_next, self._next_frame)
        t_next = max(t_next, self.time)   # the clock never runs back (ROS nodes abort on it)
        dt = t_next - self.time
        result = StepResult(time=t_next)
        if dt > _EPS:
            result.collision = self._move(dt)
        self.time = t_next
        status = self.goals.update(self.time, result.collision.what if result.collision else None)
        if status.status != IDLE:
            self.goal_status = status
        if self._next_physics <= self.time + _EPS:
            self._next_physics += self._physics_period
        if self._next_odom <= self.time + _EPS:
            result.odom_due = True
            self._next_odom += self._odom_period
        if self.camera_enabled and self._next_frame <= self.time + _EPS:
            result.frames.append(self.render_frame(self.streams))
            self._next_frame += self._frame_period
        while self._next_clock <= self.time + _EPS:
            result.clock_due = True
            self._next_clock += self._clock_period
        result.clock_due = result.clock_due or result.odom_due or bool(result.frames) or result.collision is not None
        return result

    def _near_ground_allowed(self):
        """Taking off, landing or sitting on the ground is not a ground collision."""
        return self.goals.ground_contact_allowed

    def _move(self, dt):
        before = self.drone.state.position.copy()
        self.drone.step(dt)
        after = self.drone.state.position
        contact = self.collision_checker.check_motion(before, after, self.drone_cfg.radius,
                                                      ignore_ground=self._near_ground_allowed())
        if contact is None:
            self.path_length += float(np.linalg.norm(after - before))
            return None
        # Stop where the drone last was free: a kinematic drone has no bounce to simulate.
        self.drone.state.position = before
        self.drone.emergency_stop()
        self.collisions += 1
        return Collision(stamp=self.time + dt, position=before.copy(), what=contact.what,
                         count=self.collisions)

    # --- camera ------------------------------------------------------------------------------
    def camera_poses(self):
        s = self.drone.state
        T_mb = T_map_base(s.position[0], s.position[1], s.position[2], s.yaw)
        T_ml = T_mb @ T_base_camera_link(s.gimbal_pitch, self.camera_cfg)
        return T_mb, T_ml @ T_link_color_optical(self.camera_cfg), T_ml @ T_link_depth_optical()

    def color_camera_info(self, frame_id="", stamp=None):
        """sensor_msgs/CameraInfo of the colour stream and the depth aligned to it (the lens's D)."""
        return self.color_intr.camera_info(frame_id, stamp, D=self.camera_cfg.color_distortion)

    def _rng(self, index, stream):
        # Why a generator per frame and stream: a frame's noise is then the same whichever other
        # streams are rendered (subscribed) and whatever frames came before it.
        return np.random.default_rng([self._noise_seed, index, STREAMS.index(stream)])

    def render_frame(self, streams=STREAMS):
        """The CameraFrame at the current pose with the asked ``streams`` (of STREAMS)."""
        start = self._wall()
        streams = set(streams)
        unknown = streams - set(STREAMS)
        if unknown:
            raise ValueError("unknown camera streams %s: choose from %s" % (sorted(unknown), ", ".join(STREAMS)))
        cfg = self.camera_cfg
        index = int(round(self.time / self._frame_period))
        T_mb, T_mc, T_md = self.camera_poses()
        shaded = bool(streams & {"color", "cloud"})
        view = None
        if shaded or streams & {"aligned_depth", "truth"}:
            view = self.renderer.render(T_mc, self.color_intr, want_color=shaded, rng=self._rng(index, "color"))
        aligned = depth = cloud = cloud_rgb = points = truth = None
        lens = self.color_lens
        if "aligned_depth" in streams:
            aligned = apply_depth_noise(view.z if lens is None else lens.depth(view.z), cfg.noise,
                                        self._rng(index, "aligned_depth"), cfg.depth_min, cfg.depth_max)
        if streams & {"depth", "cloud"}:
            depth, _ = self.renderer.render_depth(T_md, self.depth_intr, cfg.noise, self._rng(index, "depth"),
                                                  cfg.depth_min, cfg.depth_max, want_rgb=False)
        if "cloud" in streams:
            # Texture the cloud from the colour image, as realsense-ros does.
            cloud, cloud_rgb, points = coloured_cloud(depth, self.depth_intr, invert(T_mc) @ T_md, self.color_intr,
                                                      view.rgb, packed=True)
        if "truth" in streams:
            truth = tree_boxes(self.world, self.mesh, T_mc, self.color_intr, view, cfg.depth_max, index=self.tree_index,
                               lens=lens)
        color = None
        if "color" in streams:
            color = view.rgb if lens is None else lens.image(view.rgb)
        frame = CameraFrame(
            stamp=self.time, T_map_base=T_mb, gimbal_pitch=self.drone.state.gimbal_pitch,
            T_map_color_optical=T_mc, T_map_depth_optical=T_md, color=color,
            aligned_depth=aligned, depth=depth if "depth" in streams else None, cloud_xyz=cloud,
            cloud_rgb=cloud_rgb, cloud_points=points, truth=truth, index=index)
        frame.render_time = self._wall() - start
        self.frames_rendered += 1
        return frame
