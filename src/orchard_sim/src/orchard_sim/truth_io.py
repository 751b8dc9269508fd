"""Ground truth of a World on disk: JSON, or YAML when the path ends in .yaml / .yml.

Files are written atomically (a temporary file in the same folder, then os.replace), so a reader
never sees a half-written truth file. Lengths in metres, map frame.
"""
import dataclasses
import json

import numpy as np

from orchard_plumbing import atomic_io
from orchard_plumbing.yaml_file import read_yaml

FORMAT_VERSION = 1


def _is_yaml(path):
    return str(path).lower().endswith((".yaml", ".yml"))


def _plain(value):
    """numpy scalars and arrays to plain Python for JSON / YAML."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def tree_to_dict(tree):
    """One TreeTruth as a plain dict (the keys of a truth file's "trees" entries)."""
    return _plain(dict(id=tree.id, row=tree.row, index_in_row=tree.index_in_row, x=tree.x, y=tree.y,
                       z_ground=tree.z_ground, height=tree.height, trunk_diameter=tree.trunk_diameter,
                       crown_width=tree.crown_width, bbox_min=tree.bbox_min, bbox_max=tree.bbox_max))


def truth_to_dict(world):
    """The truth of a World as a plain dict: config, orchard corners, bounds, ground, trees."""
    cfg = world.config
    config = cfg.to_dict() if hasattr(cfg, "to_dict") else dataclasses.asdict(cfg)
    return _plain(dict(
        format_version=FORMAT_VERSION,
        units="m, map frame (x east, y north, z up)",
        config=config,
        orchard_corners=world.orchard_corners,
        bounds_min=world.bounds_min,
        bounds_max=world.bounds_max,
        ground={"slope_x": world.slope_x, "slope_y": world.slope_y},
        trees=[tree_to_dict(t) for t in world.trees],
    ))


def write_truth(world, path):
    """Write the truth of `world` to `path` (JSON, or YAML for .yaml/.yml) atomically; returns path."""
    data = truth_to_dict(world)
    if _is_yaml(path):
        import yaml
        atomic_io.write_text(path, yaml.safe_dump(data, sort_keys=False, default_flow_style=None))
    else:
        atomic_io.write_json(path, data, allow_nan=True)
    return path


def read_truth(path):
    """The dict a truth file holds (see truth_to_dict)."""
    if _is_yaml(path):
        return read_yaml(path)
    with open(path) as f:
        return json.load(f)
