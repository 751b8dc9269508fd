#!/usr/bin/env python3
"""Simulated D435i frame cost per stage: the compiled rasteriser beside the Embree ray caster.

One run, one core (this process is pinned to one CPU), the default world, a data-collection
pose between the rows. For each resolution pair (the paper's 1280x720 depth + 1280x720 colour
and the mission's 848x480 depth + 640x480 colour) and each renderer, the median ms of:

  colour       the colour image with its true depth and owners (shading, sun shadows)
  aligned      the aligned depth: the D435i noise model on the colour camera's depth
  depth        the depth image: depth-camera render within reach + noise model
  cloud        the organized xyz cloud textured from the colour image
  truth        the per-frame tree boxes
  frame        all of the above, i.e. one Simulator frame, and the frame rate it allows

The baseline is the renderer as it was before the compiled paths: the Embree ray caster with
the NumPy noise model and cloud (the same bits as the compiled ones); "x" figures are its time
over the rasteriser's.
"""
import math
import os
import platform
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))

from orchard_plumbing.cpu import cpu_name  # noqa: E402
import numpy as np  # noqa: E402

from orchard_plumbing.transforms import invert  # noqa: E402
from orchard_sim import camera_model as cm  # noqa: E402
from orchard_sim import frame_truth, mesh, native, orchard  # noqa: E402
from orchard_sim.depth_noise import apply_depth_noise, coloured_cloud  # noqa: E402
from orchard_sim.frame_memory import keep_freed_frames  # noqa: E402
from orchard_sim.lighting import lighting_for_day  # noqa: E402
from orchard_sim.raster import RasterRenderer  # noqa: E402
from orchard_sim.renderer import Renderer  # noqa: E402

REPEAT = 7
STAGES = ("colour", "aligned", "depth", "cloud", "truth")


def median_ms(fn, repeat=REPEAT):
    fn()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))


def stage_times(renderer, world, m, index, cfg, pose, di, ci, repeat):
    Td = cm.T_map_optical(*pose, cfg, stream="depth")
    Tc = cm.T_map_optical(*pose, cfg, stream="color")
    rng = np.random.default_rng(0)
    view = renderer.render(Tc, ci)
    depth, _ = renderer.render_depth(Td, di, cfg.noise, rng, cfg.depth_min, cfg.depth_max, want_rgb=False)
    T_cd = invert(Tc) @ Td
    return {
        "colour": median_ms(lambda: renderer.render(Tc, ci, rng=rng), repeat),
        "aligned": median_ms(lambda: apply_depth_noise(view.z, cfg.noise, rng, cfg.depth_min, cfg.depth_max), repeat),
        "depth": median_ms(lambda: renderer.render_depth(Td, di, cfg.noise, rng, cfg.depth_min, cfg.depth_max,
                                                         want_rgb=False), repeat),
        "cloud": median_ms(lambda: coloured_cloud(depth, di, T_cd, ci, view.rgb), repeat),
        "truth": median_ms(lambda: frame_truth.tree_boxes(world, m, Tc, ci, view, cfg.depth_max, index), repeat),
    }


def main():
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    keep_freed_frames()     # as make_renderer does for the simulator, for both renderers
    world = orchard.generate_world()
    m = mesh.build_mesh(world)
    cfg = cm.CameraConfig()
    light = lighting_for_day(0)
    start = time.perf_counter()
    raster = RasterRenderer(m, light)
    raster_setup = time.perf_counter() - start
    start = time.perf_counter()
    raycast = Renderer(m, light)
    raycast_setup = time.perf_counter() - start
    index = frame_truth.TreeVertexIndex(m)
    t = world.trees[len(world.trees) // 2]
    pose = (t.x, t.y + 2.0, 1.5, -math.pi / 2, 0.1)      # 2 m from a middle-row tree, gimbal 0.1 rad down
    print("CPU: %s (one core of %d; rasteriser loops: %s); %s" % (
        cpu_name(), os.cpu_count(), native.isa(),
        platform.platform()))
    print("world: %d trees, %d triangles; set-up: rasteriser %.2f s (mesh chunks + sun depth map), "
          "Embree %.2f s" % (len(world.trees), m.n_triangles, raster_setup, raycast_setup))
    for name, (dw, dh), (cw, ch) in (("paper (1280x720 depth + 1280x720 colour)", (1280, 720), (1280, 720)),
                                     ("mission (848x480 depth + 640x480 colour)", (848, 480), (640, 480))):
        di = cm.PinholeCamera.from_fov(dw, dh, *cm.D435I_FOV_DEG[("depth", dw, dh)])
        ci = cm.PinholeCamera.from_fov(cw, ch, *cm.D435I_FOV_DEG[("color", cw, ch)])
        fast = stage_times(raster, world, m, index, cfg, pose, di, ci, REPEAT)
        native.available, compiled = (lambda: False), native.available   # the NumPy paths
        try:
            base = stage_times(raycast, world, m, index, cfg, pose, di, ci, 3)
        finally:
            native.available = compiled
        fast_frame, base_frame = sum(fast.values()), sum(base.values())
        print("\n%s, ms per frame (median):" % name)
        print("  %-8s %12s %12s %8s" % ("stage", "rasteriser", "ray caster", "speed-up"))
        for stage in STAGES:
            print("  %-8s %12.1f %12.1f %7.1fx" % (stage, fast[stage], base[stage], base[stage] / max(fast[stage], 1e-6)))
        print("  %-8s %12.1f %12.1f %7.1fx   -> %.1f Hz vs %.1f Hz on one core" % (
            "frame", fast_frame, base_frame, base_frame / fast_frame, 1e3 / fast_frame, 1e3 / base_frame))


if __name__ == "__main__":
    main()
