"""scout_and_map's parameter table: one default each, equal to config/scout_and_map.yaml and
config/scouting.yaml; the keys its launch sets are known; a misspelt key is refused by name."""
import os

import pytest
import yaml

from orchard_bringup.flight.scout_params import SCOUTING_CLEARANCE, ScoutAndMapParams, ScoutingParams, as_scout_dict
from orchard_plumbing.params import ConfigError, defaults, read_params

CONFIG = os.path.join(os.path.dirname(__file__), "..", "..", "config")
WORLD = dict(field_length=10.0, field_width=6.0, tallest_tree=3.0)


def _yaml(name):
    with open(os.path.join(CONFIG, name)) as f:
        return yaml.safe_load(f)


def test_the_yaml_files_hold_the_table_defaults():
    table = defaults(ScoutAndMapParams)
    for key in ("field_length", "field_width", "tallest_tree", "output"):   # set by the launch file
        del table[key]
    assert table.pop("scouting") == _yaml("scouting.yaml") == defaults(ScoutingParams)
    assert table == _yaml("scout_and_map.yaml")
    assert ScoutingParams().clearance == SCOUTING_CLEARANCE == 0.5


def test_what_the_launch_sets_is_read():
    values = dict(_yaml("scout_and_map.yaml"), scouting=dict(_yaml("scouting.yaml"), fov_horizontal=0, margin=0),
                  lane_pass=True, output="/tmp/x", **WORLD)
    p = read_params(ScoutAndMapParams, values, prefix="~")
    assert p.scouting.fov_horizontal == 0.0 and p.field_length == 10.0
    d = as_scout_dict(p)
    assert d["scouting"]["clearance"] == 0.5 and d["speed"] == 2.0


def test_misspelt_missing_and_mistyped_keys_are_refused():
    with pytest.raises(ConfigError, match="~scouting/clearence.*clearance"):
        read_params(ScoutAndMapParams, dict(WORLD, scouting=dict(clearence=1.0)), prefix="~")
    with pytest.raises(ConfigError, match="~tallest_tree.*required"):
        read_params(ScoutAndMapParams, dict(field_length=1.0, field_width=1.0), prefix="~")
    with pytest.raises(ConfigError, match="~lane_pass"):
        read_params(ScoutAndMapParams, dict(WORLD, lane_pass="yes"), prefix="~")
    with pytest.raises(ConfigError, match="~scouting/clearance"):
        read_params(ScoutAndMapParams, dict(WORLD, scouting=dict(clearance=0.0)), prefix="~")
