#!/usr/bin/env python3
"""Simulated D435i frame cost on the default world (one core, ms per frame, median of N).

Baseline, measured in the same run: the bare Embree ray cast of a frame (true depth only). The
other figures are the full products: colour (shading + sun shadows), noisy depth, noisy depth with
the rgb of the same rays (for the xyz + rgb cloud), and the per-frame tree boxes.
"""
import math
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))

import numpy as np  # noqa: E402

from orchard_sim import camera_model as cm  # noqa: E402
from orchard_sim import frame_truth, mesh, orchard  # noqa: E402
from orchard_sim.lighting import lighting_for_day  # noqa: E402
from orchard_sim.renderer import Renderer  # noqa: E402

REPEAT = 7


def median_ms(fn):
    fn()
    times = []
    for _ in range(REPEAT):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))


def main():
    world = orchard.generate_world()
    m = mesh.build_mesh(world)
    cfg = cm.CameraConfig()
    renderer = Renderer(m, lighting_for_day(0))
    index = frame_truth.TreeVertexIndex(m)
    rng = np.random.default_rng(0)
    t = world.trees[len(world.trees) // 2]
    # Data-collection pose: between two rows, 2 m from a tree, gimbal slightly down.
    pose = (t.x, t.y + 2.0, 1.5, -math.pi / 2, 0.1)
    print("world: %d trees, %d triangles" % (len(world.trees), m.n_triangles))
    for w, h, depth_fov, color_fov in ((1280, 720, (87.0, 58.0), (69.0, 42.0)),
                                       (640, 480, (71.2, 58.0), (54.5, 42.0))):
        di = cm.Intrinsics.from_fov(w, h, *depth_fov)
        ci = cm.Intrinsics.from_fov(w, h, *color_fov)
        Td = cm.T_map_optical(*pose, cfg, stream="depth")
        Tc = cm.T_map_optical(*pose, cfg, stream="color")
        cast = median_ms(lambda: renderer.render(Td, di, want_color=False))
        colour = median_ms(lambda: renderer.render(Tc, ci))
        depth = median_ms(lambda: renderer.render_depth(Td, di, cfg.noise, rng, cfg.depth_min, cfg.depth_max,
                                                        want_rgb=False))
        depth_rgb = median_ms(lambda: renderer.render_depth(Td, di, cfg.noise, rng, cfg.depth_min,
                                                            cfg.depth_max))
        view = renderer.render(Tc, ci, want_color=False)
        boxes = median_ms(lambda: frame_truth.tree_boxes(world, m, Tc, ci, view, cfg.depth_max, index))
        print("%dx%d: ray cast (baseline) %.1f ms | colour %.1f ms (%.2fx) | noisy depth %.1f ms (%.2fx) | "
              "depth + cloud rgb %.1f ms (%.2fx) | tree boxes %.1f ms"
              % (w, h, cast, colour, colour / cast, depth, depth / cast, depth_rgb, depth_rgb / cast, boxes))


if __name__ == "__main__":
    main()
