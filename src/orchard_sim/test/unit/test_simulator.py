"""The simulator loop: event schedule, goals and collisions, and agreement between streams."""
import math

import numpy as np
import pytest

from orchard_plumbing.params import ConfigError
from orchard_plumbing.transforms import invert
from orchard_sim.camera_model import CameraConfig, StreamConfig
from orchard_sim.depth_noise import DepthNoiseConfig
from orchard_sim.drone import DroneConfig
from orchard_sim.goal import ABORTED, ACTIVE, PREEMPTED, SUCCEEDED, FlyToGoal
from orchard_sim.orchard import generate_world
from orchard_sim.sim_config import SimConfig
from orchard_sim.simulator import Simulator, default_home
from orchard_sim.world_config import WorldConfig


def small_camera(fps=10.0, noise=None):
    return CameraConfig(depth=StreamConfig(640, 480, 71.2, 58.0, fps),
                        color=StreamConfig(640, 480, 54.5, 42.0, fps),
                        noise=noise or DepthNoiseConfig())


@pytest.fixture(scope="module")
def world():
    return generate_world(WorldConfig())


def make_sim(world, camera=None, enabled=True, **sim):
    return Simulator(world, DroneConfig(), camera or small_camera(), SimConfig(camera_enabled=enabled, **sim))


def run_goal(sim, goal, limit=120.0):
    accepted, message, seq = sim.start_goal(goal)
    assert accepted, message
    while sim.time < limit:
        result = sim.step()
        status = sim.status_of(seq)
        if status.done:
            return status, result
    raise AssertionError("goal did not finish in %.0f s" % limit)


def test_frames_are_stamped_exactly_at_k_over_fps_and_none_is_skipped(world):
    sim = make_sim(world, small_camera(fps=15.0))
    stamps = []
    while sim.time < 1.0:
        stamps += [f.stamp for f in sim.step().frames]
    assert len(stamps) == 16                      # 0, 1/15, ..., 15/15
    assert np.allclose(stamps, np.arange(16) / 15.0, atol=1e-9)


def test_the_clock_never_runs_back_when_the_camera_resumes_late_in_a_mission(world):
    # After 4587 s of 1/200 s physics steps, 13761 / 3 Hz rounds a few ns below the clock: the
    # frame is due now, not in the past (ROS's clock jumping back aborted a 10 x 30 mission).
    sim = make_sim(world, small_camera(fps=3.0), enabled=False)
    sim.time = sim._next_physics = sim._next_odom = sum([0.005] * 917400)
    assert 13761 * (1.0 / 3.0) < sim.time
    sim.set_camera_enabled(True)
    last = sim.time
    for _ in range(50):
        t = sim.step().time
        assert t >= last, (t, last)
        last = t


def test_disabled_camera_renders_nothing_and_resumes_on_the_frame_grid(world):
    sim = make_sim(world, small_camera(fps=10.0), enabled=False)
    while sim.time < 0.5:
        assert not sim.step().frames
    sim.set_camera_enabled(True)
    stamps = []
    while sim.time < 0.75:
        stamps += [f.stamp for f in sim.step().frames]
    assert stamps and stamps[0] == pytest.approx(0.5) and np.allclose(np.diff(stamps), 0.1)


def test_odom_is_due_at_its_rate(world):
    sim = make_sim(world, enabled=False, odom_rate=50.0)
    due = 0
    while sim.time < 1.0 - 1e-9:
        due += sim.step().odom_due
    assert due == 51                              # t = 0, 0.02, ..., 1.0


def test_clock_is_due_at_its_rate_and_with_every_frame(world):
    sim = make_sim(world, enabled=True, odom_rate=10.0, clock_rate=20.0)
    due, ticks = [], 0
    while sim.time < 1.0 - 1e-9:
        r = sim.step()
        ticks += 1
        if r.clock_due:
            due.append(r.time)
        if r.frames or r.odom_due:
            assert r.clock_due                    # every stamped message has its clock
    assert ticks == 101 and 21 <= len(due) < ticks    # 20 Hz plus the frames' times, not 100 Hz
    assert np.all(np.diff(due) <= 0.05 + 1e-9)


def test_colour_and_depth_rates_must_agree(world):
    camera = CameraConfig(depth=StreamConfig(640, 480, 71.2, 58.0, 15.0), color=StreamConfig(640, 480, 54.5, 42.0, 30.0))
    with pytest.raises(ConfigError) as err:
        make_sim(world, camera)
    assert err.value.param == "camera/color/fps"


def test_takeoff_fly_land_without_collision(world):
    sim = make_sim(world, enabled=False)
    hx, hy, _ = default_home(world)
    assert sim.drone.state.landed and sim.drone.state.position[0] == pytest.approx(hx)
    accepted, message, seq = sim.start_takeoff()
    assert accepted, message
    while not sim.status_of(seq).done:
        sim.step()
    assert sim.status_of(seq).status == SUCCEEDED
    status, _ = run_goal(sim, FlyToGoal(hx + 3.0, hy, 1.5, 0.0))
    assert status.status == SUCCEEDED, status.message
    accepted, _, seq = sim.start_landing()
    while not sim.status_of(seq).done:
        sim.step()
    assert sim.status_of(seq).status == SUCCEEDED
    assert sim.drone.state.landed and sim.collisions == 0
    assert sim.path_length == pytest.approx(1.5 + 3.0 + 1.5, abs=0.1)


def test_a_path_through_a_stem_aborts_with_a_collision_and_stops_the_drone(world):
    sim = make_sim(world, enabled=False)
    sim.start_takeoff()
    tree = world.trees[0]
    while sim.goals.active:
        sim.step()
    status, _ = run_goal(sim, FlyToGoal(tree.x, tree.y - 1.8, 0.6, math.pi / 2))
    assert status.status == SUCCEEDED, status.message
    status, result = run_goal(sim, FlyToGoal(tree.x, tree.y + 1.8, 0.6, math.pi / 2))
    assert status.status == ABORTED
    assert "collision with tree %d" % tree.id in status.message
    assert sim.collisions == 1
    assert np.linalg.norm(sim.drone.state.velocity) == 0.0
    # The drone stopped short of the tree: its sphere is free.
    assert sim.collision_checker.check_sphere(sim.drone.state.position, sim.drone_cfg.radius,
                                              ignore_ground=True) is None
    assert sim.drone.state.position[1] < tree.y


def test_bad_goals_are_refused_and_a_new_goal_preempts(world):
    sim = make_sim(world, enabled=False)
    accepted, message, _ = sim.start_goal(FlyToGoal(float("nan"), 0.0, 1.0, 0.0))
    assert not accepted and "x" in message
    accepted, message, _ = sim.start_goal(FlyToGoal(0.0, 0.0, 1000.0, 0.0))
    assert not accepted and "bound" in message
    sim.start_takeoff()
    while sim.goals.active:
        sim.step()
    hx, hy, _ = default_home(world)
    _, _, first = sim.start_goal(FlyToGoal(hx + 6.0, hy, 1.5, 0.0))
    for _ in range(50):
        sim.step()
    assert sim.status_of(first).status == ACTIVE
    _, _, second = sim.start_goal(FlyToGoal(hx, hy, 1.5, 0.0))
    assert sim.status_of(first).status == PREEMPTED
    sim.preempt_goal(second)
    assert sim.status_of(second).status == PREEMPTED


def test_cloud_colour_image_and_aligned_depth_agree_through_the_frames(world):
    """A cloud point, moved into the colour optical frame, lands on the colour pixel whose
    aligned depth equals its z (noise off): the streams agree to within a pixel."""
    sim = make_sim(world, small_camera(noise=DepthNoiseConfig.noiseless()))
    tree = world.trees[1]
    sim.drone.set_position([tree.x, tree.y - 2.0, 1.2], landed=False)
    sim.drone.state.yaw = math.pi / 2
    frame = sim.render_frame()
    pts = frame.cloud_xyz.reshape(-1, 3)
    pts = pts[np.isfinite(pts[:, 2])]
    assert len(pts) > 10000
    T_color_depth = invert(frame.T_map_color_optical) @ frame.T_map_depth_optical
    q = pts @ T_color_depth[:3, :3].T + T_color_depth[:3, 3]
    uv, z = sim.color_intr.project(q)
    u, v = np.rint(uv[:, 0]).astype(int), np.rint(uv[:, 1]).astype(int)
    inside = (u >= 0) & (u < sim.color_intr.width) & (v >= 0) & (v < sim.color_intr.height)
    u, v, z = u[inside], v[inside], z[inside]
    aligned = frame.aligned_depth[v, u]
    valid = aligned > 0
    close = np.abs(aligned[valid] - z[valid]) < 0.02
    # Pixels on depth edges may differ (the other camera sees around the edge); most agree.
    assert close.mean() > 0.9
    # The tree's pixels in the cloud carry the tree's bark / leaf colours, not sky.
    assert frame.cloud_rgb.reshape(-1, 3)[np.isfinite(frame.cloud_xyz.reshape(-1, 3)[:, 2])].mean() > 10
    # Truth: the tree in front of the camera is in the frame's boxes.
    ids = {b.tree_id for b in frame.truth}
    assert tree.id in ids


def test_a_distorting_colour_lens_gives_raw_images_boxes_and_camera_info_d(world):
    """With camera/color_distortion the colour and aligned depth are the raw images of that lens:
    rectified with camera_info's D they give back the pinhole render; the truth boxes move with them."""
    from orchard_plumbing.rectify import Rectifier
    coeffs = [0.14, -0.45, 0.001, -0.002, 0.40]
    cam = small_camera(noise=DepthNoiseConfig.noiseless())
    lensed = CameraConfig(depth=cam.depth, color=cam.color, noise=cam.noise, color_distortion=coeffs)
    tree = world.trees[1]
    frames = []
    for camera in (cam, lensed):
        sim = make_sim(world, camera)
        sim.drone.set_position([tree.x + 0.9, tree.y - 2.0, 1.2], landed=False)
        sim.drone.state.yaw = math.pi / 2
        frames.append((sim, sim.render_frame()))
    (pin_sim, pin), (raw_sim, raw) = frames
    info = raw_sim.color_camera_info("camera_color_optical_frame")
    assert list(info.D) == coeffs and not any(pin_sim.color_camera_info().D)
    assert not np.array_equal(raw.color, pin.color)
    back = Rectifier(info).depth(raw.aligned_depth)
    inner = (slice(40, -40), slice(40, -40))
    both = (back[inner] > 0) & (pin.aligned_depth[inner] > 0)
    assert both.mean() > 0.3
    assert np.mean(np.abs(back[inner][both] - pin.aligned_depth[inner][both]) < 0.02) > 0.95
    box_pin = {b.tree_id: b for b in pin.truth}[tree.id]
    box_raw = {b.tree_id: b for b in raw.truth}[tree.id]
    assert (box_raw.x_min, box_raw.x_max) != (box_pin.x_min, box_pin.x_max)
    assert abs(box_raw.x_min - box_pin.x_min) < 30 and abs(box_raw.y_max - box_pin.y_max) < 30
