#!/usr/bin/env python3
"""Simulator core speed: full frame cost, real-time factor of a flight, world build time.

bench_camera.py times the render stages one by one; this one times what the simulator really does:

* world generation + mesh (+ the Simulator's Embree scene and collision checker) for the paper's
  default 15-tree world and for 10 rows x 30 trees;
* ``Simulator.render_frame`` (colour + aligned depth + depth + organized cloud with rgb + tree
  boxes) per frame, at 1280x720 and 640x480 (median and 90th percentile over a flight);
* the real-time factor (sim seconds per wall second) the Simulator core reaches stepping a flight
  between the rows with the camera at 15 Hz (real_time_factor = 0: as fast as it can), and as a
  baseline the same flight with the camera off (physics, collisions and goals only).

Everything runs on one core of this process; the machine's core count is printed for context.
"""
import argparse
import math
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))

import numpy as np  # noqa: E402
from orchard_plumbing.cpu import cpu_name  # noqa: E402

from orchard_sim import mesh, orchard  # noqa: E402
from orchard_sim.camera_model import CameraConfig  # noqa: E402
from orchard_sim.drone import DroneConfig  # noqa: E402
from orchard_sim.goal import FlyToGoal  # noqa: E402
from orchard_sim.sim_config import SimConfig  # noqa: E402
from orchard_sim.simulator import Simulator  # noqa: E402
from orchard_sim.world_config import WorldConfig  # noqa: E402


def median_s(fn, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def bench_world(cfg, repeat):
    gen = median_s(lambda: orchard.generate_world(cfg), repeat)
    world = orchard.generate_world(cfg)
    tess = median_s(lambda: mesh.build_mesh(world), repeat)
    m = mesh.build_mesh(world)
    camera = CameraConfig()
    sim_s = median_s(lambda: Simulator(world, DroneConfig(), camera, SimConfig(camera_enabled=False)),
                     max(1, repeat // 2))
    print("world %d rows x %d trees: generate %.0f ms + mesh %.0f ms = %.0f ms (%d triangles); "
          "Simulator construction (mesh + Embree scene + collision checker) %.0f ms"
          % (cfg.rows, cfg.trees_per_row, 1e3 * gen, 1e3 * tess, 1e3 * (gen + tess), m.n_triangles,
             1e3 * sim_s), flush=True)


def lane_flight(sim, sim_seconds):
    """Fly up and down the lane between rows 0 and 1 facing row 0 (data collection); returns
    (wall seconds, sim seconds, render times, frames, collisions)."""
    wc = sim.world.config
    origin, along, across = orchard.row_frame(wc)
    v = 0.5 * wc.row_spacing if wc.rows > 1 else -2.0
    z = float(sim.world.ground_z(origin[0], origin[1])) + 1.5
    ends = [origin + u * along + v * across for u in (-1.0, (wc.trees_per_row - 1) * wc.tree_spacing + 1.0)]
    facing = -across if v > 0 else across
    yaw = math.atan2(facing[1], facing[0])
    start = ends[0]
    sim.drone.set_position([start[0], start[1], z], landed=False)
    sim.drone.state.yaw = yaw
    sim.drone.state.gimbal_pitch = 0.1
    leg = 1
    sim.start_goal(FlyToGoal(x=float(ends[leg][0]), y=float(ends[leg][1]), z=z, yaw=yaw, speed=1.0,
                             gimbal_pitch=0.1))
    renders = []
    t0_sim = sim.time
    t0 = time.perf_counter()
    while sim.time - t0_sim < sim_seconds:
        result = sim.step()
        renders += [f.render_time for f in result.frames]
        if sim.goal_status.done:
            leg = 1 - leg
            sim.start_goal(FlyToGoal(x=float(ends[leg][0]), y=float(ends[leg][1]), z=z, yaw=yaw, speed=1.0,
                                     gimbal_pitch=0.1))
    return time.perf_counter() - t0, sim.time - t0_sim, renders, sim.collisions


def bench_flight(world, w, h, fps, sim_seconds):
    camera = CameraConfig.from_dict({"depth": {"width": w, "height": h, "fps": fps},
                                     "color": {"width": w, "height": h, "fps": fps}})
    sim = Simulator(world, DroneConfig(), camera, SimConfig(real_time_factor=0.0))
    sim.render_frame()   # warm-up: Embree's first traversal, cached pixel rays
    wall, simt, renders, collisions = lane_flight(sim, sim_seconds)
    r = np.array(renders) * 1e3
    rtf = simt / wall
    print("%dx%d at %g Hz: Simulator.render_frame median %.0f ms, p90 %.0f ms (%d frames) | real-time factor "
          "reached %.3f (%.1f sim s in %.1f wall s; 1 / (fps x median frame) = %.3f) | collisions %d"
          % (w, h, fps, np.median(r), np.percentile(r, 90), len(r), rtf, simt, wall,
             1e3 / (fps * np.median(r)), collisions), flush=True)
    return rtf


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sim-seconds", type=float, default=10.0, help="sim time flown per resolution (10)")
    parser.add_argument("--fps", type=float, default=15.0, help="camera rate (15)")
    args = parser.parse_args()
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    print("machine: %s, %d cores (%d usable by this process), load average %.2f; the simulator core runs on "
          "one core" % (cpu_name(), os.cpu_count(), usable, os.getloadavg()[0]), flush=True)
    bench_world(WorldConfig(), repeat=5)
    bench_world(WorldConfig(rows=10, trees_per_row=30), repeat=3)

    world = orchard.generate_world(WorldConfig())
    # Baseline: the same flight without rendering (physics at 100 Hz, odom, collisions, goals).
    sim = Simulator(world, DroneConfig(), CameraConfig(), SimConfig(real_time_factor=0.0, camera_enabled=False))
    wall, simt, _, _ = lane_flight(sim, 20.0)
    print("camera off (baseline): real-time factor %.0f (%.0f sim s in %.2f wall s)" % (simt / wall, simt, wall),
          flush=True)
    for w, h in ((1280, 720), (640, 480)):
        bench_flight(world, w, h, args.fps, args.sim_seconds)


if __name__ == "__main__":
    main()
