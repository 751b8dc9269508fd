"""WorldConfig: documented defaults, validation naming the bad field, dict and YAML round trips."""
import dataclasses
import os

import pytest
import yaml

from orchard_plumbing.params import ConfigError
from orchard_sim.world_config import WorldConfig

WORLD_YAML = os.path.join(os.path.dirname(__file__), "..", "..", "config", "world.yaml")


def test_defaults_are_the_papers_orchard_and_valid():
    cfg = WorldConfig()
    assert cfg.validate() is cfg
    assert (cfg.rows, cfg.trees_per_row, cfg.n_trees) == (3, 5, 15)
    assert (cfg.row_spacing, cfg.tree_spacing, cfg.row_angle) == (4.0, 1.5, 0.0)
    assert (cfg.height_min, cfg.height_max, cfg.season, cfg.missing) == (1.5, 3.0, "leafy", 0)
    assert cfg.forest is True and cfg.forest_distance == 8.0


@pytest.mark.parametrize("values, param", [
    (dict(row_spacing=-4.0), "row_spacing"),
    (dict(row_spacing=1.0), "row_spacing"),              # rows closer than the trees in them
    (dict(tree_spacing=0.0), "tree_spacing"),
    (dict(tree_spacing=60.0), "tree_spacing"),
    (dict(rows=0), "rows"),
    (dict(trees_per_row=0), "trees_per_row"),
    (dict(rows=2.5), "rows"),
    (dict(height_min=2.5, height_max=2.0), "height_max"),
    (dict(height_min=0.0), "height_min"),
    (dict(height_max=12.0), "height_max"),
    (dict(season="winter"), "season"),
    (dict(missing=15), "missing"),
    (dict(missing=-1), "missing"),
    (dict(trunk_diameter_min=0.08, trunk_diameter_max=0.04), "trunk_diameter_max"),
    (dict(branch_count_min=5, branch_count_max=3), "branch_count_max"),
    (dict(branch_angle_max=95.0), "branch_angle_max"),
    (dict(leaf_density=1.5), "leaf_density"),
    (dict(vegetation_fraction=-0.1), "vegetation_fraction"),
    (dict(slope_deg=15.0), "slope_deg"),
    (dict(forest="yes"), "forest"),
    (dict(forest_distance=0.0), "forest_distance"),
    (dict(position_jitter=1.0), "position_jitter"),
    (dict(max_altitude=3.0), "max_altitude"),
    (dict(seed=-1), "seed"),
    (dict(row_spacing=float("nan")), "row_spacing"),
])
def test_invalid_values_name_the_field_and_its_range(values, param):
    with pytest.raises(ConfigError) as err:
        WorldConfig(**values)
    assert err.value.param == param
    assert param in str(err.value) and "allowed" in str(err.value)


def test_missing_error_gives_the_allowed_range():
    with pytest.raises(ConfigError) as err:
        WorldConfig(rows=3, trees_per_row=5, missing=15)
    assert "[0, 14]" in str(err.value.allowed)


def test_validate_catches_changes_after_construction():
    cfg = WorldConfig()
    cfg.rows = 0
    with pytest.raises(ConfigError) as err:
        cfg.validate()
    assert err.value.param == "rows"


def test_from_dict_refuses_unknown_keys_by_name():
    with pytest.raises(ConfigError) as err:
        WorldConfig.from_dict({"rows": 2, "tress_per_row": 4})
    assert err.value.param == "tress_per_row"


def test_from_dict_and_to_dict_round_trip():
    cfg = WorldConfig.from_dict({"rows": 2.0, "trees_per_row": 7, "row_angle": 30, "season": "leafless"})
    assert cfg.rows == 2 and isinstance(cfg.rows, int)
    assert cfg.row_angle == 30.0 and isinstance(cfg.row_angle, float)
    again = WorldConfig.from_dict(cfg.to_dict())
    assert again == cfg
    assert set(cfg.to_dict()) == {f.name for f in dataclasses.fields(WorldConfig)}


def test_world_yaml_documents_every_key_with_its_default():
    with open(WORLD_YAML) as f:
        text = f.read()
    values = yaml.safe_load(text)
    assert values == WorldConfig().to_dict()
    for line in text.splitlines():
        if line and not line.startswith("#"):
            assert "# (" in line, "undocumented line: " + line
