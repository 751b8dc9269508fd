"""Evaluation frames for the point cloud pipeline, rendered with the orchard_sim core (no ROS).

The paper recorded its test frames with the D435i held horizontal, flying between the rows
(sec. 5, 8.1): here the camera moves along a lane at a fixed height and distance from one row,
looking across at it, and every frame is written as

* ``frame_NNNN.pcd``: the organized cloud (x y z float32, W x H, NaN invalid) in
  ``camera_depth_optical_frame``, exactly the points of the simulator's /camera/depth/color/points;
* ``frame_NNNN_owner.npz``: (H, W) int16 ``owner`` of each pixel (tree id >= 0, orchard_sim.world
  OWNER_* codes, -100 for sky), for the evaluation's cluster-to-tree matching;
* one line of ``frames.json``: pose ``T_map_optical``, intrinsics, gimbal pitch and the per-tree
  frame truth (orchard_sim.frame_truth.TreeBox, in depth-image pixels), plus the world's trees.

A dataset is deterministic in (world seed, season, day, noise seed, poses).
"""
import json
import math
import os
from dataclasses import asdict, dataclass, field

import numpy as np
from orchard_plumbing import atomic_io

FRAMES_INDEX = "frames.json"
FORMAT_VERSION = 1


@dataclass
class FramesConfig:
    """What to render (lengths in m, angles in degrees)."""
    seed: int = 101                 # world seed: the evaluation uses seeds nothing was tuned on
    season: str = "leafy"           # leafy | leafless
    day: int = 3                    # lighting (irrelevant for depth, kept for the record)
    rows: int = 5                   # 5 rows x 5 trees: the paper's 25 test trees (sec. 8.1)
    trees_per_row: int = 5
    row_spacing: float = 4.0
    tree_spacing: float = 1.5
    height_min: float = 1.5
    height_max: float = 3.0
    camera_distance: float = 2.6    # horizontal, from the row centre line to the camera
    camera_height: float = 1.2      # above the ground, optical centre
    pitch_deg: float = 0.0          # gimbal pitch, + = looking down (the paper: horizontal)
    step: float = 0.35              # between frames along the lane
    frames_per_row: int = 22        # 5 rows x 22 = the paper's 110 frames (sec. 8.1)
    width: int = 1280               # D435i depth stream (the paper: 1280x720, sec. 5)
    height: int = 720
    noise: bool = True              # D435i depth noise model of orchard_sim
    noise_seed: int = 7
    flying_pixel_prob: float = 0.0  # with noise: flying pixels at depth edges (orchard_sim's model)
    world_overrides: dict = field(default_factory=dict)   # any other WorldConfig key

    def world_config(self):
        from orchard_sim.world_config import WorldConfig
        values = dict(seed=self.seed, season=self.season, day=self.day, rows=self.rows,
                      trees_per_row=self.trees_per_row, row_spacing=self.row_spacing,
                      tree_spacing=self.tree_spacing, height_min=self.height_min,
                      height_max=self.height_max)
        values.update(self.world_overrides)
        return WorldConfig(**values)


def lane_poses(world, cfg):
    """[(row, x, y, yaw)] of the camera (optical centre xy) along the lane before each row.

    The camera looks across at row ``r`` from the lane on its -across side, ``camera_distance``
    from the row centre line, and moves along the row so every tree is seen several times.
    """
    from orchard_sim.orchard import row_frame
    wc = world.config
    origin, along, across = row_frame(wc)
    yaw = math.atan2(across[1], across[0])          # base_link x (camera forward) = +across
    length = (wc.trees_per_row - 1) * wc.tree_spacing
    n = cfg.frames_per_row
    # Centred on the row, spaced by `step` (or spread over the row when it is too long).
    span = cfg.step * (n - 1)
    u = np.linspace(0.5 * (length - span), 0.5 * (length + span), n) if n > 1 else np.array([0.5 * length])
    poses = []
    for r in range(wc.rows):
        v = r * wc.row_spacing - cfg.camera_distance
        for ui in u:
            xy = origin + ui * along + v * across
            poses.append((r, float(xy[0]), float(xy[1]), yaw))
    return poses


def camera_setup(cfg):
    from orchard_sim.camera_model import D435I_FOV_DEG, CameraConfig, StreamConfig
    from orchard_sim.depth_noise import DepthNoiseConfig
    hfov, vfov = D435I_FOV_DEG.get(("depth", cfg.width, cfg.height), (87.0, 58.0))
    cam = CameraConfig(depth=StreamConfig(cfg.width, cfg.height, hfov, vfov, 15.0),
                       noise=(DepthNoiseConfig(flying_pixel_prob=cfg.flying_pixel_prob) if cfg.noise
                              else DepthNoiseConfig.noiseless()))
    return cam


class Frame:
    """One rendered frame: its record (frames.json entry), depth (m, 0 invalid), cloud, owner."""

    def __init__(self, record, depth, cloud, owner, T_map_optical, base_pose):
        self.record = record
        self.depth = depth            # (H, W) float32 m, 0 = invalid (the D435i model)
        self.cloud = cloud            # (H, W, 3) float32 optical frame, NaN invalid
        self.owner = owner            # (H, W) int16
        self.T_map_optical = T_map_optical
        self.base_pose = base_pose    # (x, y, z, yaw, pitch) of base_link and the gimbal


def iter_frames(cfg, limit=None, world=None):
    """Renders the frames of ``cfg`` one by one; yields Frame objects (and builds the world once)."""
    from orchard_sim.camera_model import T_map_optical
    from orchard_sim.depth_noise import apply_depth_noise, depth_to_cloud
    from orchard_sim.frame_truth import TreeVertexIndex, tree_boxes
    from orchard_sim.lighting import lighting_for_day
    from orchard_sim.mesh import build_mesh
    from orchard_sim.orchard import generate_world
    from orchard_sim.raster import make_renderer

    world = world or generate_world(cfg.world_config())
    mesh = build_mesh(world)
    renderer = make_renderer(mesh, lighting_for_day(cfg.day), shadows=False)
    index = TreeVertexIndex(mesh)
    cam = camera_setup(cfg)
    intr = cam.depth_intrinsics()
    rng = np.random.default_rng(cfg.noise_seed)
    pitch = math.radians(cfg.pitch_deg)
    poses = lane_poses(world, cfg)
    if limit is not None:
        poses = poses[:limit]
    for k, (row, x, y, yaw) in enumerate(poses):
        # base_link such that the optical centre is at (x, y, camera_height above the ground)
        # (camera_link pivots at (mount_x, 0, mount_z) of base_link).
        zg = float(world.ground_z(x, y))
        T_probe = T_map_optical(x, y, 0.0, yaw, pitch, cam, "depth")
        z_base = zg + cfg.camera_height - T_probe[2, 3]
        dx, dy = x - T_probe[0, 3], y - T_probe[1, 3]
        bx, by = x + dx, y + dy
        T = T_map_optical(bx, by, z_base, yaw, pitch, cam, "depth")
        view = renderer.render(T, intr, want_color=False)
        depth = apply_depth_noise(view.z, cam.noise, rng, cam.depth_min, cam.depth_max)
        cloud = depth_to_cloud(depth, intr)
        boxes = tree_boxes(world, mesh, T, intr, view, cam.depth_max, index=index)
        in_range = in_range_fractions(view, cam.depth_max)
        for b in boxes:
            b.in_range_fraction = in_range.get(b.tree_id, 0.0)
        record = dict(
            name="frame_%04d" % k, row=row, T_map_optical=T.tolist(), pitch_deg=cfg.pitch_deg,
            intrinsics=dict(width=intr.width, height=intr.height, fx=intr.fx, fy=intr.fy,
                            cx=intr.cx, cy=intr.cy),
            depth_max=cam.depth_max,
            trees=[_box_dict(b) for b in boxes])
        yield Frame(record, depth, cloud, view.owner.astype(np.int16), T, (bx, by, z_base, yaw, pitch))


def render_frames(cfg, out_dir, limit=None, compressed=True, progress=None):
    """Render the frames of ``cfg`` into ``out_dir``; returns the list of frame records."""
    from orchard_sim.orchard import generate_world
    from orchard_sim.truth_io import tree_to_dict

    from .pcd_io import write_pcd

    os.makedirs(out_dir, exist_ok=True)
    world = generate_world(cfg.world_config())
    records = []
    total = len(lane_poses(world, cfg)) if limit is None else limit
    for frame in iter_frames(cfg, limit=limit, world=world):
        name = frame.record["name"]
        write_pcd(os.path.join(out_dir, name + ".pcd"), frame.cloud, compressed=compressed)
        with atomic_io.open_atomic(os.path.join(out_dir, name + "_owner.npz"), "wb") as f:
            np.savez_compressed(f, owner=frame.owner)
        records.append(frame.record)
        if progress:
            progress(len(records), total)
    index_doc = dict(format_version=FORMAT_VERSION, config=asdict(cfg),
                     frame="camera_depth_optical_frame",
                     world_trees=[tree_to_dict(t) for t in world.trees], frames=records)
    atomic_io.write_text(os.path.join(out_dir, FRAMES_INDEX), json.dumps(index_doc))
    return records


def in_range_fractions(view, depth_max):
    """{tree id: fraction of its pixels whose true depth is within depth_max}."""
    own = view.owner.ravel()
    trees = own >= 0
    if not trees.any():
        return {}
    ids = own[trees]
    near = (view.z.ravel()[trees] <= depth_max)
    total = np.bincount(ids)
    inside = np.bincount(ids, weights=near.astype(np.float64), minlength=len(total))
    return {int(i): float(inside[i] / total[i]) for i in np.flatnonzero(total)}


def _box_dict(b):
    d = asdict(b)
    d["in_range_fraction"] = float(getattr(b, "in_range_fraction", 0.0))
    return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in d.items()}

