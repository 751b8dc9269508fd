"""truth_io: JSON and YAML round trips of a world's truth, written atomically."""
import os

import numpy as np
import pytest

from orchard_sim.orchard import generate_world
from orchard_sim.truth_io import read_truth, write_truth
from orchard_sim.world_config import WorldConfig


@pytest.mark.parametrize("name", ["truth.json", "truth.yaml", "sub/dir/truth.yml"])
def test_round_trip(tmp_path, name):
    world = generate_world(WorldConfig(missing=2, row_angle=20.0))
    path = str(tmp_path / name)
    assert write_truth(world, path) == path
    data = read_truth(path)
    assert WorldConfig.from_dict(data["config"]) == world.config
    assert np.allclose(data["orchard_corners"], world.orchard_corners, atol=1e-12)
    assert data["bounds_min"] == pytest.approx(list(world.bounds_min))
    assert data["bounds_max"] == pytest.approx(list(world.bounds_max))
    assert len(data["trees"]) == 13
    for t, d in zip(world.trees, data["trees"]):
        assert (d["id"], d["row"], d["index_in_row"]) == (t.id, t.row, t.index_in_row)
        for key in ("x", "y", "z_ground", "height", "trunk_diameter", "crown_width"):
            assert d[key] == pytest.approx(getattr(t, key), abs=1e-12)
        assert d["bbox_min"] == pytest.approx(list(t.bbox_min)) and d["bbox_max"] == pytest.approx(list(t.bbox_max))
    # Atomic write: only the final file is left in the folder.
    assert os.listdir(os.path.dirname(path)) == [os.path.basename(path)]


def test_rewrite_replaces_the_file(tmp_path):
    path = str(tmp_path / "truth.json")
    write_truth(generate_world(WorldConfig(seed=1)), path)
    write_truth(generate_world(WorldConfig(seed=2, rows=1)), path)
    data = read_truth(path)
    assert data["config"]["seed"] == 2 and len(data["trees"]) == 5
    assert os.listdir(str(tmp_path)) == ["truth.json"]
