"""Evaluation frames from an orchard_sim ``make_dataset --rgbd png|pcd`` export (no ROS).

make_dataset writes, per RGB-D sample of a split (orchard_sim/dataset.py):

* ``rgbd/SPLIT/NAME_depth.png`` (16UC1, mm, 0 = invalid) and ``NAME_depth_camera_info.yaml``
  (sensor_msgs/CameraInfo as realsense-ros publishes it), or ``rgbd/SPLIT/NAME.pcd`` (organized
  x y z rgb, depth optical frame) with ``--rgbd pcd``; the colour frame is not needed here;
* ``rgbd/SPLIT/NAME_depth_owner.npz``: what each depth pixel sees (tree id >= 0, world.OWNER_*);
* ``truth/SPLIT/NAME.json``: the depth camera's tree boxes (``depth_trees``: ``box_px``,
  ``fully_in_view``, ``in_range_fraction``, ...) and the world it came from;
* ``worlds/test_seed_N.json`` (and ``train_seed_N.json``): every tree of every world used.

``convert_export(export, out_dir)`` turns that into the folder layout the evaluation reads
(frames.py's: ``NAME.pcd`` organized x y z, ``NAME_owner.npz``, ``frames.json``). The cloud is
built from the depth image and the camera_info's K exactly as the nodelet's depth input does
(``depthToCloud`` in src/ros/conversions.cpp, the realsense-ros point cloud: z = d * scale,
x = (u - cx) / fx * z, y = (v - cy) / fy * z in float32, NaN outside [depth_min, depth_max]).
Tree ids of the n-th world met become ``n * WORLD_ID_STRIDE + id``, so that trees of different worlds
stay apart in the per-tree height statistics.
"""
import json
import os
from dataclasses import dataclass

import numpy as np
from orchard_plumbing import atomic_io
from orchard_plumbing.camera import PinholeCamera, depth_to_points
from orchard_plumbing.yaml_file import YamlFileError, read_yaml

from .frames import FRAMES_INDEX, FORMAT_VERSION
from .pcd_io import write_pcd

EXPORT_CONFIG = "dataset.json"        # orchard_sim.dataset.CONFIG_FILE
WORLD_ID_STRIDE = 1000                # global tree id = world number * stride + id in its world


class ExportError(ValueError):
    """A make_dataset folder the evaluation cannot use; the message names what is missing."""


@dataclass
class DepthToCloud:
    """The nodelet's depth input parameters (its defaults: realsense-ros mm, 0.1-10 m)."""
    depth_scale: float = 0.001
    depth_min: float = 0.1
    depth_max: float = 10.0


def is_export(folder):
    """True when ``folder`` is a make_dataset export (it has dataset.json)."""
    return os.path.exists(os.path.join(folder, EXPORT_CONFIG))


def read_camera_info_k(path):
    """(width, height, fx, fy, cx, cy) of a camera_info YAML (rostopic echo layout)."""
    try:
        info = read_yaml(path)
    except YamlFileError as exc:
        raise ExportError(str(exc)) from None
    try:
        k = [float(v) for v in info["K"]]
        width, height = int(info["width"]), int(info["height"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ExportError("%s: not a camera_info with width, height and K (%s)" % (path, exc))
    if len(k) != 9 or not (k[0] > 0.0 and k[4] > 0.0):
        raise ExportError("%s: K has no valid focal length" % path)
    return PinholeCamera(width, height, float(k[0]), float(k[4]), float(k[2]), float(k[5]))


def depth_to_cloud(depth, intr, params=DepthToCloud()):
    """(H, W, 3) float32 organized cloud of a 16UC1 (raw units) or float (m) depth image."""
    depth = np.asarray(depth)
    h, w = depth.shape
    if (w, h) != (intr.width, intr.height):
        raise ExportError("depth image %dx%d but camera_info %dx%d" % (w, h, intr.width, intr.height))
    if depth.dtype == np.uint16:
        z = (depth.astype(np.float64) * params.depth_scale).astype(np.float32)
    else:
        z = depth.astype(np.float32)
    # The nodelet's arithmetic: ray factors in double, rounded to float, times the float depth.
    return depth_to_points(z, intr, params.depth_min, params.depth_max)


def _read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as exc:
        raise ExportError("%s: %s" % (path, exc))


def _export_samples(export, splits):
    """[(split, truth dict)] of the RGB-D samples of ``splits``, in name order."""
    out = []
    for split in splits:
        folder = os.path.join(export, "truth", split)
        if not os.path.isdir(folder):
            continue
        for name in sorted(os.listdir(folder)):
            if name.endswith(".json"):
                truth = _read_json(os.path.join(folder, name))
                if truth.get("files", {}).get("depth") or truth.get("files", {}).get("cloud"):
                    out.append((split, truth))
    return out


def _frame_cloud(export, truth, params):
    files = truth["files"]
    if files.get("depth"):
        import cv2
        info = read_camera_info_k(os.path.join(export, files["depth_camera_info"]))
        path = os.path.join(export, files["depth"])
        depth = cv2.imread(path, cv2.IMREAD_ANYDEPTH)
        if depth is None or depth.dtype != np.uint16:
            raise ExportError("%s: not a 16-bit depth PNG" % path)
        return depth_to_cloud(depth, info, params), info
    from orchard_sim.dataset import read_pcd
    xyz, _ = read_pcd(os.path.join(export, files["cloud"]))
    info = read_camera_info_k(os.path.join(export, files["depth_camera_info"]))
    return xyz.astype(np.float32), info


def _box(rec, offset):
    """A make_dataset depth_trees record as frames.py's box dict (global tree id)."""
    x0, y0, x1, y1 = rec["box_px"]
    return dict(tree_id=offset + int(rec["tree_id"]), x_min=x0, y_min=y0, x_max=x1, y_max=y1,
                fully_in_view=bool(rec["fully_in_view"]), in_depth_range=bool(rec["in_depth_range"]),
                visible_fraction=rec["visible_fraction"], pixel_count=rec["pixel_count"],
                distance=rec["distance"], height=rec["height"],
                in_range_fraction=float(rec["in_range_fraction"]))


def missing_for_scoring(truth):
    """What a sample lacks for the section 8 scoring (empty when nothing): older exports have
    neither the per-pixel owner of the depth frame nor each tree's in-range fraction."""
    missing = []
    if "depth_owner" not in truth.get("files", {}):
        missing.append("rgbd/<split>/NAME_depth_owner.npz (what each depth pixel sees)")
    if "depth_trees" not in truth:
        missing.append("truth depth_trees (the depth camera's tree boxes)")
    elif any("in_range_fraction" not in r for r in truth["depth_trees"]):
        missing.append("depth_trees[].in_range_fraction (share of a tree's pixels within the depth range)")
    return missing


def convert_export(export, out_dir, splits=("test",), params=DepthToCloud(), progress=None):
    """Write the evaluation folder of a make_dataset export's RGB-D ``splits`` into ``out_dir``;
    returns its frames.json document. Reuses an earlier conversion of the same export."""
    export = os.path.abspath(export)
    meta = _read_json(os.path.join(export, EXPORT_CONFIG))
    if not os.path.exists(os.path.join(export, "COMPLETE")):
        raise ExportError("%s: no COMPLETE marker (an interrupted make_dataset export?)" % export)
    index_path = os.path.join(out_dir, FRAMES_INDEX)
    source = dict(export=export, splits=list(splits), depth_to_cloud=params.__dict__,
                  complete_mtime=os.path.getmtime(os.path.join(export, "COMPLETE")))
    if os.path.exists(index_path):
        old = _read_json(index_path)
        if old.get("source") == source:
            return old
    samples = _export_samples(export, splits)
    if not samples:
        raise ExportError("%s: no RGB-D frames in split(s) %s: export with --rgbd png|pcd and --rgbd-splits"
                          % (export, ",".join(splits)))
    gaps = missing_for_scoring(samples[0][1])
    if gaps:
        raise ExportError("%s was exported without %s: export it again with this orchard_sim"
                          % (export, "; ".join(gaps)))
    cfg = meta.get("config", {})
    os.makedirs(out_dir, exist_ok=True)
    worlds, records, seasons, world_config = {}, [], set(), None
    for k, (split, truth) in enumerate(samples):
        w = truth["world"]
        key = (w["pool"], int(w["seed"]))
        if key not in worlds:
            doc = _read_json(os.path.join(export, "worlds", "%s_seed_%d.json" % key))
            off = len(worlds) * WORLD_ID_STRIDE
            world_config = world_config or doc.get("config", {})
            worlds[key] = (off, [dict(t, id=off + int(t["id"]), world_seed=key[1]) for t in doc["trees"]])
        offset = worlds[key][0]
        seasons.add(w["season"])
        name = truth["name"]
        cloud, intr = _frame_cloud(export, truth, params)
        with np.load(os.path.join(export, truth["files"]["depth_owner"])) as z:
            owner = z["owner"].astype(np.int32)
        if owner.shape != cloud.shape[:2]:
            raise ExportError("%s: owner image %s but depth %s" % (name, owner.shape, cloud.shape[:2]))
        owner = np.where(owner >= 0, owner + offset, owner)
        write_pcd(os.path.join(out_dir, name + ".pcd"), cloud, compressed=False)
        with atomic_io.open_atomic(os.path.join(out_dir, name + "_owner.npz"), "wb") as f:
            np.savez_compressed(f, owner=owner)
        records.append(dict(
            name=name, split=split, world_seed=int(w["seed"]), day=w.get("day"),
            T_map_optical=truth["camera"].get("T_map_depth_optical"),
            pitch_deg=float(np.degrees(truth["camera"]["base_link"]["gimbal_pitch"])),
            camera_height=truth["camera"].get("height_above_ground"), standoff=truth["camera"].get("standoff"),
            intrinsics=intr.fields(), depth_max=truth.get("depth_range", [0.0, 3.0])[1],
            trees=[_box(r, offset) for r in truth["depth_trees"]]))
        if progress:
            progress(k + 1, len(samples))
    test = splits == ("test",) or list(splits) == ["test"]
    season = seasons.pop() if len(seasons) == 1 else "mixed"
    days = cfg.get("test_days" if test else "days", [None])
    config = dict(source="make_dataset", season=season,
                  seed=cfg.get("test_seed" if test else "seed"), day=days[0] if days else None,
                  rows=world_config.get("rows"), trees_per_row=world_config.get("trees_per_row"),
                  camera_distance="%s-%s" % (cfg.get("standoff_min"), cfg.get("standoff_max")),
                  camera_height="%s-%s" % (cfg.get("camera_height_min"), cfg.get("camera_height_max")),
                  pitch_deg="%s-%s" % (cfg.get("pitch_min_deg"), cfg.get("pitch_max_deg")),
                  world_seeds=sorted({r["world_seed"] for r in records}), frames=len(records))
    doc = dict(format_version=FORMAT_VERSION, config=config, source=source, frame="camera_depth_optical_frame",
               world_trees=[t for _, trees in worlds.values() for t in trees], frames=records)
    atomic_io.write_text(index_path, json.dumps(doc))
    return doc
