"""YOLO-format tree detection dataset from the simulated orchard (the paper's sec. 5 data, ROS-free).

The paper trained YOLOv3 on 900 images (800 with apple trees, 100 negatives of ground vegetation
and background forest, 80/20 train/validation) and tested on 214 images of other trees taken on
another day, all resized to 416x416, with boxes enclosing the whole tree including minor branches.
``export_dataset(DatasetConfig(...), out_dir)`` renders the same with the simulated D435i colour
camera:

* positives: the camera stands in a lane ("between the rows"), facing a row at a stand-off of
  1.5-3 m from the row centre line, 1-2 m above the ground, yaw jittered around "facing the row",
  gimbal horizontal or slightly pitched; every ``images_per_world`` images come from a new world
  (seed + k), so the trees vary;
* negatives: either at the orchard edge facing outward (background forest, ground) or looking down
  at a clump of lane vegetation; kept only when no pixel of the rendered View belongs to a tree;
* test: other world seeds (``test_seed`` + k), another day's lighting and by default the leafless
  season, as the paper's test set.

Layout of ``out_dir`` (PyTorch-YOLOv3 / Darknet / Ultralytics read it as is)::

    images/{train,valid,test}/NAME.jpg    416x416 (or .png)
    labels/{train,valid,test}/NAME.txt    "0 cx cy w h" per labelled tree, normalised; empty = negative
    truth/{train,valid,test}/NAME.json    per-image ground truth (see sample_truth)
    rgbd/{train,valid,test}/NAME_*        optional RGB-D frames (rgbd = png | pcd), each with
                                          NAME_depth_owner.npz: (H, W) int16 ``owner`` of every
                                          depth pixel (tree id >= 0, world.OWNER_*, -100 sky)
    worlds/{train,test}_seed_N.json       truth of every world used (truth_io format)
    train.txt valid.txt test.txt          absolute image paths, one a line
    classes.names  orchard.data  data.yaml
    dataset.json                          the configuration and the labelling rule
    COMPLETE                              written last, with the counts

Labelling rule (LABEL_* constants; every tree in view is in the truth JSON with the reason it was
or was not labelled): a tree whose box touches the image gets a label when

* at least LABEL_MIN_IN_IMAGE (15 %) of its mesh vertices project into the image: a tree cut by the
  image border is labelled with its box clipped to the image, as annotators do, but a sliver of a
  crown at the border is not;
* at least LABEL_MIN_VISIBLE (30 %) of its in-image vertices are not hidden by other objects
  (frame_truth.TreeBox.visible_fraction): a tree mostly hidden behind another is not labelled;
* its clipped box is at least LABEL_MIN_SIDE (2 %, 8 px at 416) of the image on both sides and
  at least LABEL_MIN_PIXELS (0.05 %) of the image's pixels see the tree first.

Everything is written atomically (temporary name, then os.replace); ``COMPLETE`` comes last, so a
folder without it is an interrupted export (``dataset_status``). Same configuration, same files
(every frame draws from its own random stream, so ``jobs`` does not change the output; the
image lists hold absolute paths and so depend on ``out_dir``).
"""
import json
import math
import os
import shutil
from dataclasses import asdict, dataclass, field

import cv2
import numpy as np

from orchard_plumbing import atomic_io
from orchard_plumbing.camera import PinholeCamera
from orchard_plumbing.transforms import invert

from .camera_model import D435I_FOV_DEG, CameraConfig, T_map_optical
from .depth_noise import apply_depth_noise, coloured_cloud, to_depth_image_mm
from .frame_truth import TreeVertexIndex, tree_boxes, yolo_label
from .lighting import lighting_for_day
from .mesh import build_mesh
from .orchard import generate_world, orchard_rectangle_uv, row_frame
from .raster import make_renderer
from .truth_io import write_truth
from .world import OWNER_VEGETATION
from .world_config import SEASONS, WorldConfig

FORMAT_VERSION = 1
CLASS_NAMES = ("apple_tree",)
COMPLETE_MARKER = "COMPLETE"
CONFIG_FILE = "dataset.json"
SPLITS = ("train", "valid", "test")
RGBD_MODES = ("none", "png", "pcd")
COLOR_FRAME = "camera_color_optical_frame"
DEPTH_FRAME = "camera_depth_optical_frame"

# Labelling rule (module docstring).
LABEL_MIN_IN_IMAGE = 0.15
LABEL_MIN_VISIBLE = 0.30
LABEL_MIN_SIDE = 0.02
LABEL_MIN_PIXELS = 0.0005

DRONE_CLEARANCE = 0.3      # m: a camera pose is kept this far outside every tree crown (drone radius)
MAX_POSE_TRIES = 200       # poses tried per image before giving up with an error
_POOL_CODE = {"train": 1, "negative": 2, "test": 3}


class DatasetError(ValueError):
    """A dataset configuration that cannot be exported; the message names the parameter."""


@dataclass
class DatasetConfig:
    """What ``export_dataset`` renders; the defaults are the paper's dataset (sec. 5, 8)."""
    train: int = 800                 # training-pool images with trees
    negatives: int = 100             # training-pool images without any tree pixel
    val_fraction: float = 0.2        # of the positives and of the negatives, to valid/
    test: int = 214                  # test images (all with trees)
    seed: int = 0                    # training worlds: seed, seed + 1, ...; also the poses
    test_seed: int = 1000            # test worlds: test_seed, test_seed + 1, ...
    days: tuple = (0,)               # lighting days of the training worlds (cycled over worlds)
    test_days: tuple = (7,)          # lighting days of the test worlds
    season: str = "leafy"            # training worlds
    test_season: str = "leafless"    # test worlds (the paper's test trees were leafless)
    rgbd: str = "none"               # none | png (depth PNG mm + camera_info + colour) | pcd (x y z rgb)
    rgbd_splits: tuple = ("test",)   # splits that get RGB-D frames (the point cloud evaluation's)
    width: int = 1280                # colour (and depth) stream resolution of the rendering
    height: int = 720
    image_size: int = 416            # YOLO images are resized to image_size x image_size
    image_format: str = "jpg"        # jpg | png
    jpeg_quality: int = 95
    images_per_world: int = 50       # a new world every this many images
    world: dict = field(default_factory=dict)   # WorldConfig overrides (rows, trees_per_row, ...)
    standoff_min: float = 1.5        # m, camera to the centre line of the row it faces
    standoff_max: float = 3.0
    camera_height_min: float = 1.0   # m above the ground (colour optical centre)
    camera_height_max: float = 2.0
    yaw_jitter_deg: float = 15.0     # std of the yaw around "facing the row" (clipped at 2 std)
    pitch_min_deg: float = -5.0      # gimbal pitch, + = looking down
    pitch_max_deg: float = 12.0
    shadows: bool = True

    def validate(self):
        for name in ("train", "negatives", "test"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or v < 0:
                raise DatasetError("%s = %r: must be an integer >= 0" % (name, v))
        if self.train + self.negatives + self.test == 0:
            raise DatasetError("train + negatives + test = 0: nothing to export")
        if not 0.0 <= self.val_fraction < 1.0:
            raise DatasetError("val_fraction = %r: must be in [0, 1)" % self.val_fraction)
        for name in ("seed", "test_seed"):
            if int(getattr(self, name)) < 0:
                raise DatasetError("%s = %r: must be >= 0" % (name, getattr(self, name)))
        self.days = tuple(int(d) for d in np.atleast_1d(self.days))
        self.test_days = tuple(int(d) for d in np.atleast_1d(self.test_days))
        if not self.days or not self.test_days or min(self.days + self.test_days) < 0:
            raise DatasetError("days / test_days: need at least one day each, all >= 0")
        for name in ("season", "test_season"):
            if getattr(self, name) not in SEASONS:
                raise DatasetError("%s = %r: must be one of %s" % (name, getattr(self, name), "|".join(SEASONS)))
        if self.rgbd not in RGBD_MODES:
            raise DatasetError("rgbd = %r: must be one of %s" % (self.rgbd, "|".join(RGBD_MODES)))
        self.rgbd_splits = tuple(self.rgbd_splits)
        bad = [s for s in self.rgbd_splits if s not in SPLITS]
        if bad:
            raise DatasetError("rgbd_splits %s: each must be one of %s" % (bad, "|".join(SPLITS)))
        if not (16 <= self.width <= 4096 and 16 <= self.height <= 4096):
            raise DatasetError("resolution %dx%d: width and height must be in [16, 4096]" % (self.width, self.height))
        if not 32 <= self.image_size <= 4096:
            raise DatasetError("image_size = %r: must be in [32, 4096]" % self.image_size)
        if self.image_format not in ("jpg", "png"):
            raise DatasetError("image_format = %r: must be jpg or png" % self.image_format)
        if self.images_per_world < 1:
            raise DatasetError("images_per_world = %r: must be >= 1" % self.images_per_world)
        if not 0.3 < self.standoff_min <= self.standoff_max:
            raise DatasetError("standoff_min/max = %r/%r: need 0.3 < min <= max"
                               % (self.standoff_min, self.standoff_max))
        if not 0.2 <= self.camera_height_min <= self.camera_height_max:
            raise DatasetError("camera_height_min/max = %r/%r: need 0.2 <= min <= max"
                               % (self.camera_height_min, self.camera_height_max))
        if not -30.0 <= self.pitch_min_deg <= self.pitch_max_deg <= 60.0:
            raise DatasetError("pitch_min/max_deg = %r/%r: need -30 <= min <= max <= 60"
                               % (self.pitch_min_deg, self.pitch_max_deg))
        # Training and test worlds must be different trees (the paper's test set, sec. 5).
        train_seeds, test_seeds = set(self.world_seeds("train")), set(self.world_seeds("test"))
        if train_seeds & test_seeds:
            raise DatasetError("test_seed = %d: test world seeds %d..%d overlap the training seeds %d..%d; "
                               "choose test_seed >= %d" % (self.test_seed, min(test_seeds), max(test_seeds),
                                                           min(train_seeds), max(train_seeds),
                                                           max(train_seeds) + 1))
        self.world_config("train", 0)   # raises a ConfigError naming a bad world key
        return self

    # -- worlds ---------------------------------------------------------------------------------
    def n_worlds(self, pool):
        n = self.train + self.negatives if pool == "train" else self.test
        return max(1, math.ceil(n / self.images_per_world)) if n else 0

    def world_seeds(self, pool):
        base = self.seed if pool == "train" else self.test_seed
        return [int(base) + k for k in range(self.n_worlds(pool))]

    def world_config(self, pool, k):
        """WorldConfig of world number k of a pool ('train' or 'test')."""
        days = self.days if pool == "train" else self.test_days
        values = dict(self.world)
        values.update(seed=self.world_seeds(pool)[k] if self.n_worlds(pool) else int(self.seed),
                      season=self.season if pool == "train" else self.test_season,
                      day=days[k % len(days)])
        return WorldConfig.from_dict(values)

    def to_dict(self):
        d = asdict(self)
        for k in ("days", "test_days", "rgbd_splits"):
            d[k] = list(d[k])
        return d


def stream_intrinsics(stream, width, height):
    """PinholeCamera of the D435i colour or depth stream at ``width x height``.

    The D435i's own resolutions use its FOV (camera_model.D435I_FOV_DEG); any other size (small
    test renders) keeps the stream's vertical FOV (42 deg colour, 58 deg depth) with square pixels.
    """
    fov = D435I_FOV_DEG.get((stream, int(width), int(height)))
    if fov is None:
        vfov = 42.0 if stream == "color" else 58.0
        hfov = 2.0 * math.degrees(math.atan(width / height * math.tan(math.radians(vfov) / 2.0)))
        fov = (hfov, vfov)
    return PinholeCamera.from_fov(int(width), int(height), *fov)


# --- frame plan ---------------------------------------------------------------------------------
@dataclass
class FrameSpec:
    """One image to render: where it goes and from which world."""
    name: str          # file stem
    split: str         # train | valid | test
    pool: str          # train | test (which worlds)
    kind: str          # positive | negative
    index: int         # index within its pool and kind (the random stream of its pose)
    world: int         # world number within its pool


def plan_frames(cfg):
    """Every FrameSpec of a dataset, in rendering order (grouped by world)."""
    cfg.validate()
    specs = []
    n_pos, n_neg = cfg.train, cfg.negatives
    nw = cfg.n_worlds("train")
    # Stratified 80/20: val_fraction of the positives and of the negatives go to valid/.
    rng = np.random.default_rng([int(cfg.seed), 0x5917])
    val_pos = set(rng.permutation(n_pos)[:int(round(cfg.val_fraction * n_pos))].tolist())
    val_neg = set(rng.permutation(n_neg)[:int(round(cfg.val_fraction * n_neg))].tolist())
    for i in range(n_pos):
        specs.append(FrameSpec("train_%05d" % i, "valid" if i in val_pos else "train", "train", "positive",
                               i, i * nw // n_pos))
    for j in range(n_neg):
        specs.append(FrameSpec("negative_%05d" % j, "valid" if j in val_neg else "train", "train",
                               "negative", j, j * nw // n_neg))
    nt = cfg.n_worlds("test")
    for i in range(cfg.test):
        specs.append(FrameSpec("test_%05d" % i, "test", "test", "positive", i, i * nt // cfg.test))
    specs.sort(key=lambda s: (s.pool != "train", s.world, s.kind != "positive", s.index))
    return specs


_SAID = set()


def _log_once(line):
    # A dataset renders many worlds: the renderer fallback is said once, on stderr.
    if line not in _SAID:
        _SAID.add(line)
        import sys
        print("[make_dataset] " + line, file=sys.stderr, flush=True)


# --- one world's rendering context ----------------------------------------------------------------
class WorldContext:
    """A generated world with its mesh, renderer and tree index (reused over its frames)."""

    def __init__(self, world_cfg, shadows=True):
        self.world = generate_world(world_cfg)
        self.mesh = build_mesh(self.world)
        self.renderer = make_renderer(self.mesh, lighting_for_day(world_cfg.day), shadows=shadows,
                                      seed=world_cfg.seed, log=_log_once)
        self.index = TreeVertexIndex(self.mesh)
        p = self.world.primitives
        veg = p.ell_owner == OWNER_VEGETATION
        stems = np.array([[t.x, t.y] for t in self.world.trees]).reshape(-1, 2)
        c = p.ell_center[veg]
        d = np.min(np.linalg.norm(c[:, None, :2] - stems[None, :, :], axis=2), axis=1) if len(c) else np.zeros(0)
        # Lane clumps, well away from every stem: what a negative looks down at.
        self.lane_vegetation = c[d > 1.2]


_CONTEXTS = {}


def _context(cfg, pool, k):
    key = (pool, k, json.dumps(cfg.to_dict(), sort_keys=True))
    ctx = _CONTEXTS.get(key)
    if ctx is None:
        if len(_CONTEXTS) >= 2:
            _CONTEXTS.pop(next(iter(_CONTEXTS)))
        ctx = _CONTEXTS[key] = WorldContext(cfg.world_config(pool, k), cfg.shadows)
    return ctx


# --- camera poses ---------------------------------------------------------------------------------
def base_pose_for_optical(world, cam_cfg, x, y, h, yaw, pitch):
    """(x, y, z, yaw, pitch) of base_link that puts the colour optical centre at (x, y) and h m
    above the ground there; the gimbal pivot sits off base_link (camera_model)."""
    off = T_map_optical(0.0, 0.0, 0.0, yaw, pitch, cam_cfg, stream="color")[:3, 3]
    zg = float(world.ground_z(x, y))
    return (float(x - off[0]), float(y - off[1]), float(zg + h - off[2]), float(yaw), float(pitch))


def _pose_clear(world, x, y, h):
    """True when a camera at (x, y), h above the ground, is outside every tree crown by the
    drone's clearance, inside the flight bounds and under the flight ceiling."""
    if not (world.bounds_min[0] <= x <= world.bounds_max[0] and world.bounds_min[1] <= y <= world.bounds_max[1]):
        return False
    for t in world.trees:
        if h <= t.height + DRONE_CLEARANCE and \
                math.hypot(t.x - x, t.y - y) < 0.5 * t.crown_width + DRONE_CLEARANCE:
            return False
    return True


def _lane_pose(cfg, world, rng):
    """Positive: in a lane, facing a random row at a random stand-off."""
    wc = world.config
    origin, along, across = row_frame(wc)
    row = int(rng.integers(wc.rows))
    side = 1.0 if rng.random() < 0.5 else -1.0            # which lane of the row
    d = rng.uniform(cfg.standoff_min, cfg.standoff_max)
    u = rng.uniform(-0.5 * wc.tree_spacing, (wc.trees_per_row - 0.5) * wc.tree_spacing)
    v = row * wc.row_spacing + side * d
    xy = origin + u * along + v * across
    facing = -side * across
    yaw = math.atan2(facing[1], facing[0]) + math.radians(
        np.clip(rng.normal(0.0, cfg.yaw_jitter_deg), -2 * cfg.yaw_jitter_deg, 2 * cfg.yaw_jitter_deg))
    h = rng.uniform(cfg.camera_height_min, cfg.camera_height_max)
    pitch = math.radians(rng.uniform(cfg.pitch_min_deg, cfg.pitch_max_deg))
    return dict(kind="lane", row=row, standoff=float(d), x=float(xy[0]), y=float(xy[1]), h=float(h),
                yaw=float(yaw), pitch=float(pitch))


def _edge_pose(cfg, world, rng):
    """Negative: just outside the orchard rectangle, facing outward to the forest."""
    wc = world.config
    origin, along, across = row_frame(wc)
    u0, u1, v0, v1 = orchard_rectangle_uv(wc)
    edge = int(rng.integers(4))
    out = rng.uniform(0.5, 3.0)
    if edge < 2:   # beyond the first / last row
        u, v, normal = rng.uniform(u0, u1), (v0 - out if edge == 0 else v1 + out), (-across if edge == 0 else across)
    else:          # beyond the row starts / ends
        u, v, normal = (u0 - out if edge == 2 else u1 + out), rng.uniform(v0, v1), (-along if edge == 2 else along)
    xy = origin + u * along + v * across
    yaw = math.atan2(normal[1], normal[0]) + math.radians(rng.uniform(-40.0, 40.0))
    return dict(kind="edge_outward", x=float(xy[0]), y=float(xy[1]), h=float(rng.uniform(1.0, 2.0)),
                yaw=float(yaw), pitch=float(math.radians(rng.uniform(-3.0, 20.0))))


def _vegetation_pose(cfg, ctx, rng):
    """Negative: looking down along a lane at a clump of ground vegetation; None if there is none."""
    veg = ctx.lane_vegetation
    if not len(veg):
        return None
    c = veg[int(rng.integers(len(veg)))]
    _, along, across = row_frame(ctx.world.config)
    direction = along if rng.random() < 0.5 else -along
    dist = rng.uniform(0.5, 1.0)
    xy = c[:2] - dist * direction + rng.uniform(-0.2, 0.2) * across
    h = rng.uniform(1.0, 1.6)
    zc = float(c[2]) - float(ctx.world.ground_z(xy[0], xy[1]))
    yaw = math.atan2(c[1] - xy[1], c[0] - xy[0]) + math.radians(rng.uniform(-10.0, 10.0))
    pitch = math.atan2(h - zc, math.hypot(*(c[:2] - xy))) + math.radians(rng.uniform(-5.0, 5.0))
    return dict(kind="vegetation_down", x=float(xy[0]), y=float(xy[1]), h=float(h), yaw=float(yaw),
                pitch=float(min(pitch, math.radians(85.0))))


def tree_image_fractions(index, T_map_opt, intr):
    """{tree id: fraction of its mesh vertices that project into the image} (0 behind the camera)."""
    T = np.asarray(T_map_opt, dtype=np.float64)
    p = (index.vertices - T[:3, 3]) @ T[:3, :3]
    out = {}
    for tid, sl in index.slices.items():
        q = p[sl]
        z = q[:, 2]
        front = z > 1e-3
        if not front.any():
            out[tid] = 0.0
            continue
        x = intr.fx * q[front, 0] / z[front] + intr.cx + 0.5
        y = intr.fy * q[front, 1] / z[front] + intr.cy + 0.5
        inside = np.count_nonzero((x >= 0) & (x < intr.width) & (y >= 0) & (y < intr.height))
        out[tid] = inside / float(len(z))
    return out


def label_decision(box, in_image, intr):
    """(labelled, reason) of a frame_truth.TreeBox by the labelling rule (module docstring)."""
    w = (box.x_max - box.x_min) / intr.width
    h = (box.y_max - box.y_min) / intr.height
    if in_image < LABEL_MIN_IN_IMAGE:
        return False, "only %.0f %% of the tree in the image" % (100 * in_image)
    if box.visible_fraction < LABEL_MIN_VISIBLE:
        return False, "occluded: %.0f %% visible" % (100 * box.visible_fraction)
    if min(w, h) < LABEL_MIN_SIDE:
        return False, "box too small"
    if box.pixel_count < LABEL_MIN_PIXELS * intr.width * intr.height:
        return False, "too few tree pixels (%d)" % box.pixel_count
    return True, "labelled"


def _box_record(box, tree, in_image, labelled, reason, intr):
    rec = dict(tree_id=box.tree_id, row=tree.row, index_in_row=tree.index_in_row,
               height=tree.height, trunk_diameter=tree.trunk_diameter, crown_width=tree.crown_width,
               stem_xy=[tree.x, tree.y],
               box_px=[box.x_min, box.y_min, box.x_max, box.y_max],
               full=bool(box.fully_in_view), fully_in_view=bool(box.fully_in_view),
               in_depth_range=bool(box.in_depth_range), visible_fraction=box.visible_fraction,
               in_image_fraction=float(in_image), pixel_count=box.pixel_count, distance=box.distance)
    if labelled is not None:
        rec.update(labelled=bool(labelled), reason=reason, yolo=list(yolo_label(box, intr)))
    return rec


@dataclass
class Sample:
    """One rendered dataset image and its truth."""
    spec: FrameSpec
    rgb: np.ndarray                   # (H, W, 3) uint8 colour frame at full resolution
    labels: list                      # [(cx, cy, w, h)] normalised
    truth: dict                       # the per-image truth JSON
    owner: np.ndarray = None          # (H, W) int32 View.owner of the colour frame (tree id >= 0)
    depth: np.ndarray = None          # (Hd, Wd) float32 noisy depth (m, 0 invalid), when RGB-D
    cloud: np.ndarray = None          # (Hd, Wd, 3) float32 depth-optical points, NaN invalid
    cloud_rgb: np.ndarray = None      # (Hd, Wd, 3) uint8
    depth_owner: np.ndarray = None    # (Hd, Wd) int32 View.owner of the depth frame (what each pixel sees)


def render_sample(cfg, spec, want_rgbd=None):
    """Render the image of ``spec`` (deterministic: its own random stream); returns a Sample."""
    if want_rgbd is None:
        want_rgbd = cfg.rgbd != "none" and spec.split in cfg.rgbd_splits
    ctx = _context(cfg, spec.pool, spec.world)
    world = ctx.world
    cam = CameraConfig()
    ci = stream_intrinsics("color", cfg.width, cfg.height)
    pool_code = _POOL_CODE["negative" if spec.kind == "negative" else spec.pool]
    base_seed = cfg.seed if spec.pool == "train" else cfg.test_seed
    rng = np.random.default_rng([int(base_seed), pool_code, int(spec.index)])
    negative = spec.kind == "negative"
    for attempt in range(MAX_POSE_TRIES):
        if negative:
            pose = None
            if rng.random() < 0.5:
                pose = _vegetation_pose(cfg, ctx, rng)
            pose = pose or _edge_pose(cfg, world, rng)
        else:
            pose = _lane_pose(cfg, world, rng)
        if not _pose_clear(world, pose["x"], pose["y"], pose["h"]):
            continue
        base = base_pose_for_optical(world, cam, pose["x"], pose["y"], pose["h"], pose["yaw"], pose["pitch"])
        Tc = T_map_optical(*base, cam, stream="color")
        fractions = tree_image_fractions(ctx.index, Tc, ci)
        if negative and any(f > 0 for f in fractions.values()):
            continue
        if not negative and max(fractions.values(), default=0.0) < LABEL_MIN_IN_IMAGE:
            continue
        view = ctx.renderer.render(Tc, ci, want_color=True, rng=rng)
        boxes = tree_boxes(world, ctx.mesh, Tc, ci, view, cam.depth_max, ctx.index)
        if negative:
            if np.any(view.owner >= 0):
                continue
            records, labels = [], []
            break
        records, labels = [], []
        for b in boxes:
            ok, reason = label_decision(b, fractions.get(b.tree_id, 0.0), ci)
            records.append(_box_record(b, world.tree(b.tree_id), fractions.get(b.tree_id, 0.0), ok, reason, ci))
            if ok:
                labels.append(yolo_label(b, ci))
        if labels:
            break
    else:
        raise RuntimeError("%s: no %s camera pose found in %d tries; check the world and camera ranges "
                           "(rows, spacing, standoff_min/max)" % (spec.name, spec.kind, MAX_POSE_TRIES))

    x, y, z, yaw, pitch = base
    truth = dict(
        format_version=FORMAT_VERSION, name=spec.name, split=spec.split, negative=negative,
        world=dict(pool=spec.pool, number=spec.world, seed=world.config.seed, season=world.config.season,
                   day=world.config.day, rows=world.config.rows, trees_per_row=world.config.trees_per_row),
        camera=dict(pose_kind=pose["kind"], base_link=dict(x=x, y=y, z=z, yaw=yaw, gimbal_pitch=pitch),
                    optical_centre=Tc[:3, 3].tolist(), height_above_ground=pose["h"],
                    standoff=pose.get("standoff"), facing_row=pose.get("row"),
                    T_map_color_optical=Tc.tolist(), pose_attempts=attempt + 1),
        intrinsics=dict(color=ci.fields()),
        image_size=[cfg.image_size, cfg.image_size],
        trees=records, n_labels=len(labels),
        units="m; boxes in colour-image pixel-edge coordinates [x_min, y_min, x_max, y_max] at full "
              "resolution; yolo = normalised (cx, cy, w, h), the same at any resize")
    sample = Sample(spec=spec, rgb=view.rgb, labels=labels, truth=truth, owner=view.owner)
    if want_rgbd:
        _add_rgbd(cfg, ctx, cam, base, Tc, view, rng, sample)
    return sample


def _add_rgbd(cfg, ctx, cam, base, Tc, color_view, rng, sample):
    """Noisy depth, organized cloud and the depth camera's tree truth of the sample's pose."""
    di = stream_intrinsics("depth", cfg.width, cfg.height)
    Td = T_map_optical(*base, cam, stream="depth")
    dview = ctx.renderer.render(Td, di, want_color=False)
    depth = apply_depth_noise(dview.z, cam.noise, rng, cam.depth_min, cam.depth_max)
    cloud, cloud_rgb = coloured_cloud(depth, di, invert(Tc) @ Td, color_view.intr, color_view.rgb)
    boxes = tree_boxes(ctx.world, ctx.mesh, Td, di, dview, cam.depth_max, ctx.index)
    fractions = tree_image_fractions(ctx.index, Td, di)
    in_range = depth_in_range_fractions(dview, cam.depth_max)
    sample.depth, sample.cloud, sample.depth_owner = depth, cloud, dview.owner
    sample.cloud_rgb = cloud_rgb
    sample.truth["intrinsics"]["depth"] = di.fields()
    sample.truth["camera"]["T_map_depth_optical"] = Td.tolist()
    sample.truth["camera"]["T_color_depth"] = (invert(Tc) @ Td).tolist()
    sample.truth["depth_range"] = [cam.depth_min, cam.depth_max]
    sample.truth["depth_trees"] = [
        dict(_box_record(b, ctx.world.tree(b.tree_id), fractions.get(b.tree_id, 0.0), None, None, di),
             in_range_fraction=in_range.get(b.tree_id, 0.0)) for b in boxes]


def depth_in_range_fractions(view, depth_max):
    """{tree id: share of the tree's depth pixels whose true depth is within depth_max} (a tree
    partly beyond the D435i's range is not whole in the cloud, however whole in the image)."""
    own = view.owner.ravel()
    trees = own >= 0
    if not trees.any():
        return {}
    ids = own[trees]
    total = np.bincount(ids)
    near = np.bincount(ids, weights=(view.z.ravel()[trees] <= depth_max).astype(np.float64), minlength=len(total))
    return {int(i): float(near[i] / total[i]) for i in np.flatnonzero(total)}


def owner_npz_bytes(owner):
    """Compressed .npz (key ``owner``, int16) of a per-pixel owner image."""
    import io
    buf = io.BytesIO()
    np.savez_compressed(buf, owner=np.asarray(owner).astype(np.int16))
    return buf.getvalue()


# --- writing --------------------------------------------------------------------------------------
def atomic_write(path, data):
    """Write bytes or str to ``path`` atomically (atomic_io); returns path."""
    atomic_io.write_bytes(path, data.encode() if isinstance(data, str) else data)
    return path


def _encode(ext, image, params=()):
    ok, buf = cv2.imencode("." + ext, image, list(params))
    if not ok:
        raise RuntimeError("OpenCV could not encode a .%s image" % ext)
    return buf.tobytes()


def label_text(labels):
    """YOLO label file content: one "0 cx cy w h" line per box (empty for a negative)."""
    return "".join("%d %.6f %.6f %.6f %.6f\n" % ((0,) + tuple(l)) for l in labels)


def camera_info_yaml(intr, frame_id):
    """sensor_msgs/CameraInfo as realsense-ros publishes it (``rostopic echo`` layout), YAML."""
    import yaml
    d = intr.camera_info_fields()
    info = dict(header=dict(frame_id=frame_id), height=d["height"], width=d["width"],
                distortion_model=d["distortion_model"], D=d["D"], K=d["K"], R=d["R"], P=d["P"],
                binning_x=0, binning_y=0,
                roi=dict(x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))
    return yaml.safe_dump(info, sort_keys=False, default_flow_style=None)


def pcd_bytes(cloud, rgb):
    """Organized binary PCD v0.7 with fields x y z rgb (rgb packed in a float, as PCL's PointXYZRGB)."""
    h, w = cloud.shape[:2]
    rec = np.zeros((h, w), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgb", "<u4")])
    rec["x"], rec["y"], rec["z"] = cloud[..., 0], cloud[..., 1], cloud[..., 2]
    rgb = rgb.astype(np.uint32)
    rec["rgb"] = (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]
    header = ("# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\n"
              "TYPE F F F F\nCOUNT 1 1 1 1\nWIDTH %d\nHEIGHT %d\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\n"
              "DATA binary\n" % (w, h, w * h))
    return header.encode("ascii") + rec.tobytes()


def read_pcd(path):
    """(xyz (H, W, 3) float32, rgb (H, W, 3) uint8) of a binary PCD written by pcd_bytes."""
    with open(path, "rb") as f:
        raw = f.read()
    end = raw.index(b"DATA binary\n") + len(b"DATA binary\n")
    head = dict(line.split(" ", 1) for line in raw[:end].decode("ascii").splitlines() if not line.startswith("#"))
    w, h = int(head["WIDTH"]), int(head["HEIGHT"])
    rec = np.frombuffer(raw[end:], dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgb", "<u4")]).reshape(h, w)
    xyz = np.stack([rec["x"], rec["y"], rec["z"]], axis=-1)
    c = rec["rgb"]
    rgb = np.stack([(c >> 16) & 255, (c >> 8) & 255, c & 255], axis=-1).astype(np.uint8)
    return xyz, rgb


def sample_paths(out_dir, cfg, spec):
    """Paths of the files of one sample (image, label, truth, RGB-D)."""
    s, n = spec.split, spec.name
    rgbd = os.path.join(out_dir, "rgbd", s, n)
    return dict(image=os.path.join(out_dir, "images", s, n + "." + cfg.image_format),
                label=os.path.join(out_dir, "labels", s, n + ".txt"),
                truth=os.path.join(out_dir, "truth", s, n + ".json"),
                color=rgbd + "_color.png", depth=rgbd + "_depth.png",
                color_info=rgbd + "_color_camera_info.yaml", depth_info=rgbd + "_depth_camera_info.yaml",
                cloud=rgbd + ".pcd", depth_owner=rgbd + "_depth_owner.npz")


def write_sample(out_dir, cfg, sample):
    """Write the files of a sample atomically; returns its summary for the index."""
    paths = sample_paths(out_dir, cfg, sample.spec)
    bgr = cv2.cvtColor(sample.rgb, cv2.COLOR_RGB2BGR)
    small = cv2.resize(bgr, (cfg.image_size, cfg.image_size), interpolation=cv2.INTER_AREA)
    params = (cv2.IMWRITE_JPEG_QUALITY, int(cfg.jpeg_quality)) if cfg.image_format == "jpg" else ()
    truth = dict(sample.truth)
    rel = lambda p: os.path.relpath(p, out_dir)  # noqa: E731
    truth["files"] = dict(image=rel(paths["image"]), label=rel(paths["label"]))
    if sample.depth is not None:
        di = PinholeCamera.from_fields(truth["intrinsics"]["depth"])
        ci = PinholeCamera.from_fields(truth["intrinsics"]["color"])
        if cfg.rgbd == "png":
            atomic_write(paths["color"], _encode("png", bgr))
            atomic_write(paths["depth"], _encode("png", to_depth_image_mm(sample.depth)))
            atomic_write(paths["color_info"], camera_info_yaml(ci, COLOR_FRAME))
            atomic_write(paths["depth_info"], camera_info_yaml(di, DEPTH_FRAME))
            truth["files"].update(color=rel(paths["color"]), depth=rel(paths["depth"]),
                                  color_camera_info=rel(paths["color_info"]),
                                  depth_camera_info=rel(paths["depth_info"]))
        else:
            atomic_write(paths["cloud"], pcd_bytes(sample.cloud, sample.cloud_rgb))
            atomic_write(paths["depth_info"], camera_info_yaml(di, DEPTH_FRAME))
            truth["files"].update(cloud=rel(paths["cloud"]), depth_camera_info=rel(paths["depth_info"]))
        if sample.depth_owner is not None:
            atomic_write(paths["depth_owner"], owner_npz_bytes(sample.depth_owner))
            truth["files"]["depth_owner"] = rel(paths["depth_owner"])
    atomic_write(paths["image"], _encode(cfg.image_format, small, params))
    atomic_write(paths["label"], label_text(sample.labels))
    atomic_write(paths["truth"], json.dumps(truth, indent=1) + "\n")
    return dict(name=sample.spec.name, split=sample.spec.split, image=os.path.abspath(paths["image"]),
                negative=sample.truth["negative"], labels=len(sample.labels),
                rgbd=sample.depth is not None)


def _render_and_write(job):
    out_dir, cfg, spec = job
    return write_sample(out_dir, cfg, render_sample(cfg, spec))


def _prepare_folder(out_dir, overwrite):
    """Create out_dir, or clear an earlier dataset there; refuse a foreign non-empty folder."""
    if os.path.isdir(out_dir) and os.listdir(out_dir):
        ours = os.path.exists(os.path.join(out_dir, CONFIG_FILE)) or \
            os.path.exists(os.path.join(out_dir, COMPLETE_MARKER))
        if not ours and not overwrite:
            raise DatasetError("out = %s: the folder is not empty and holds no orchard_sim dataset; "
                               "choose another folder or overwrite it" % out_dir)
        # The marker goes first: from here on the folder reads as incomplete.
        if os.path.exists(os.path.join(out_dir, COMPLETE_MARKER)):
            os.unlink(os.path.join(out_dir, COMPLETE_MARKER))
        for sub in ("images", "labels", "truth", "rgbd", "worlds"):
            shutil.rmtree(os.path.join(out_dir, sub), ignore_errors=True)
    os.makedirs(out_dir, exist_ok=True)


def export_dataset(cfg, out_dir, jobs=1, progress=True, overwrite=False, on_frame=None):
    """Render and write the whole dataset into ``out_dir``; returns the COMPLETE counts dict.

    jobs: worker processes (the output does not depend on it). progress: show a tqdm bar.
    on_frame(done, total): called after each written image (tests use it to interrupt a run).
    """
    cfg.validate()
    out_dir = os.path.abspath(out_dir)
    _prepare_folder(out_dir, overwrite)
    specs = plan_frames(cfg)
    meta = dict(format_version=FORMAT_VERSION, created_by="orchard_sim make_dataset", config=cfg.to_dict(),
                classes=list(CLASS_NAMES),
                label_rule=dict(min_in_image_fraction=LABEL_MIN_IN_IMAGE, min_visible_fraction=LABEL_MIN_VISIBLE,
                                min_box_side_fraction=LABEL_MIN_SIDE, min_pixel_fraction=LABEL_MIN_PIXELS),
                world_seeds=dict(train=cfg.world_seeds("train"), test=cfg.world_seeds("test")),
                color_intrinsics=stream_intrinsics("color", cfg.width, cfg.height).fields())
    atomic_write(os.path.join(out_dir, CONFIG_FILE), json.dumps(meta, indent=1) + "\n")
    for pool in ("train", "test"):
        for k in range(cfg.n_worlds(pool)):
            wc = cfg.world_config(pool, k)
            write_truth(generate_world(wc), os.path.join(out_dir, "worlds", "%s_seed_%d.json" % (pool, wc.seed)))

    bar = _progress(len(specs), progress)
    results = []
    job_list = [(out_dir, cfg, s) for s in specs]
    try:
        if jobs > 1:
            import multiprocessing
            with multiprocessing.get_context("fork").Pool(jobs) as pool:
                for r in pool.imap(_render_and_write, job_list, chunksize=4):
                    results.append(r)
                    bar.update(1)
                    if on_frame:
                        on_frame(len(results), len(specs))
        else:
            for job in job_list:
                results.append(_render_and_write(job))
                bar.update(1)
                if on_frame:
                    on_frame(len(results), len(specs))
    finally:
        bar.close()

    order = {s.name: i for i, s in enumerate(sorted(specs, key=lambda s: (s.split, s.name)))}
    results.sort(key=lambda r: order[r["name"]])
    counts = dict(format_version=FORMAT_VERSION, images=len(results))
    for split in SPLITS:
        rows = [r for r in results if r["split"] == split]
        atomic_write(os.path.join(out_dir, split + ".txt"), "".join(r["image"] + "\n" for r in rows))
        counts[split] = dict(images=len(rows), negatives=sum(r["negative"] for r in rows),
                             boxes=sum(r["labels"] for r in rows), rgbd=sum(r["rgbd"] for r in rows))
    _write_trainer_files(out_dir)
    atomic_write(os.path.join(out_dir, COMPLETE_MARKER), json.dumps(counts, indent=1) + "\n")
    return counts


def _write_trainer_files(out_dir):
    names = os.path.join(out_dir, "classes.names")
    atomic_write(names, "".join(n + "\n" for n in CLASS_NAMES))
    # PyTorch-YOLOv3 / Darknet .data file.
    atomic_write(os.path.join(out_dir, "orchard.data"),
                 "classes=%d\ntrain=%s\nvalid=%s\ntest=%s\nnames=%s\nbackup=%s\n"
                 % (len(CLASS_NAMES), os.path.join(out_dir, "train.txt"), os.path.join(out_dir, "valid.txt"),
                    os.path.join(out_dir, "test.txt"), names, os.path.join(out_dir, "backup")))
    # Ultralytics-style data.yaml.
    atomic_write(os.path.join(out_dir, "data.yaml"),
                 "path: %s\ntrain: train.txt\nval: valid.txt\ntest: test.txt\nnc: %d\nnames: [%s]\n"
                 % (out_dir, len(CLASS_NAMES), ", ".join("'%s'" % n for n in CLASS_NAMES)))


class _SimpleProgress:
    def __init__(self, total):
        self.total, self.n, self.step = total, 0, max(1, total // 20)

    def update(self, k):
        self.n += k
        if self.n % self.step == 0 or self.n == self.total:
            print("[make_dataset] %d / %d images" % (self.n, self.total), flush=True)

    def close(self):
        pass


class _NoProgress:
    def update(self, k):
        pass

    def close(self):
        pass


def _progress(total, enabled):
    if not enabled:
        return _NoProgress()
    try:
        from tqdm import tqdm
        return tqdm(total=total, unit="img", desc="make_dataset", dynamic_ncols=True)
    except ImportError:
        return _SimpleProgress(total)


@dataclass
class DatasetStatus:
    complete: bool
    message: str
    counts: dict = None


def dataset_status(out_dir):
    """Is ``out_dir`` a complete dataset? Checks the COMPLETE marker and the image lists against it."""
    marker = os.path.join(out_dir, COMPLETE_MARKER)
    if not os.path.isdir(out_dir):
        return DatasetStatus(False, "%s does not exist" % out_dir)
    if not os.path.exists(marker):
        n = sum(len(files) for _, _, files in os.walk(os.path.join(out_dir, "images")))
        return DatasetStatus(False, "%s is incomplete: no %s marker (an interrupted export? %d images so far)"
                             % (out_dir, COMPLETE_MARKER, n))
    try:
        with open(marker) as f:
            counts = json.load(f)
    except (OSError, ValueError) as exc:
        return DatasetStatus(False, "%s: unreadable %s marker: %s" % (out_dir, COMPLETE_MARKER, exc))
    for split in SPLITS:
        lst = os.path.join(out_dir, split + ".txt")
        if not os.path.exists(lst):
            return DatasetStatus(False, "%s: %s missing" % (out_dir, lst), counts)
        with open(lst) as f:
            images = [line.strip() for line in f if line.strip()]
        if len(images) != counts[split]["images"]:
            return DatasetStatus(False, "%s: %s lists %d images, COMPLETE says %d"
                                 % (out_dir, lst, len(images), counts[split]["images"]), counts)
        missing = [p for p in images if not os.path.exists(p)]
        if missing:
            return DatasetStatus(False, "%s: %d listed images missing, e.g. %s" % (out_dir, len(missing), missing[0]),
                                 counts)
    summary = ", ".join("%s %d images (%d negatives, %d boxes)" % (s, counts[s]["images"], counts[s]["negatives"],
                                                                  counts[s]["boxes"]) for s in SPLITS)
    return DatasetStatus(True, "%s is complete: %s" % (out_dir, summary), counts)


def world_overrides_from_args(args):
    """WorldConfig keys given on a command line (argparse Namespace, None = not given)."""
    keys = ("rows", "trees_per_row", "row_spacing", "tree_spacing", "row_angle", "missing",
            "height_min", "height_max", "ground_clutter")
    return {k: getattr(args, k) for k in keys if getattr(args, k, None) is not None}


def add_world_arguments(parser, with_seed_season_day=False):
    """The world args of the launch files, for the command-line wrappers."""
    g = parser.add_argument_group("world (defaults: config/world.yaml)")
    g.add_argument("--rows", type=int, help="tree rows (3)")
    g.add_argument("--trees-per-row", type=int, help="planting slots per row (5)")
    g.add_argument("--row-spacing", type=float, help="m between row centre lines (4.0)")
    g.add_argument("--tree-spacing", type=float, help="m between trees along a row (1.5)")
    g.add_argument("--row-angle", type=float, help="degrees between the rows and the map x axis (0)")
    g.add_argument("--missing", type=int, help="planting slots left empty at random (0)")
    g.add_argument("--height-min", type=float, help="m, shortest tree (1.5)")
    g.add_argument("--height-max", type=float, help="m, tallest tree (3.0)")
    g.add_argument("--ground-clutter", type=float, help="0..1: drip line, clods and grass tufts along the rows (0)")
    if with_seed_season_day:
        g.add_argument("--seed", type=int, default=0, help="world seed (0)")
        g.add_argument("--season", choices=SEASONS, default="leafy", help="leafy | leafless (leafy)")
        g.add_argument("--day", type=int, default=0, help="lighting of the day (0)")
    return g


def parse_resolution(text):
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise DatasetError("resolution %r: expected WIDTHxHEIGHT, e.g. 1280x720" % text)
    return w, h
