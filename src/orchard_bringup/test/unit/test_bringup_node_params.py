"""The mission's and tree_fusion's parameter tables: one default each, equal to their YAML files;
the keys mission.launch and perception.launch set are known; a misspelt key is refused by name."""
import os

import pytest
import yaml

from orchard_bringup.fusion.node_params import FusionNodeParams
from orchard_bringup.mission.config import MissionConfig
from orchard_bringup.flight.scout_params import ScoutingParams
from orchard_bringup.mission.node_params import MissionNodeParams
from orchard_plumbing.params import ConfigError, defaults, read_params

CONFIG = os.path.join(os.path.dirname(__file__), "..", "..", "config")


def _yaml(name):
    with open(os.path.join(CONFIG, name)) as f:
        return yaml.safe_load(f)


def test_mission_yaml_holds_the_table_defaults():
    doc = _yaml("mission.yaml")
    MissionConfig.from_dict(doc.pop("collection"))
    table = defaults(MissionNodeParams)
    for key in ("field_length", "field_width", "tallest_tree", "output", "scouting", "collection"):
        del table[key]
    assert doc == table


def test_mission_reads_what_mission_launch_sets():
    values = dict(_yaml("mission.yaml"), field_length=24.0, field_width=9, tallest_tree=3.5, lane_pass=True,
                  output="/tmp/m", scouting=dict(defaults(ScoutingParams), fov_horizontal=0, margin=0.0))
    values["collection"].update(record_time=2, inject_plan_failure="[1, 3]", inject_plan_failure_attempts=-1)
    p = read_params(MissionNodeParams, values, prefix="~")
    assert p.field_width == 9.0 and p.bag_compression == "lz4"
    assert MissionConfig.from_dict(p.collection).inject_plan_failure == [1, 3]
    with pytest.raises(ConfigError, match="~ready_timout.*ready_timeout"):
        read_params(MissionNodeParams, dict(values, ready_timout=10.0), prefix="~")


def test_fusion_node_block_holds_the_table_defaults_and_refuses_typos():
    assert _yaml("fusion.yaml")["node"] == defaults(FusionNodeParams)
    p = read_params(FusionNodeParams, dict(use_gate=False, output="/tmp/f", source="bag"), prefix="~node/")
    assert p.use_gate is False and p.source == "bag"
    with pytest.raises(ConfigError, match="~node/use_gat.*use_gate"):
        read_params(FusionNodeParams, dict(use_gat=False), prefix="~node/")
    with pytest.raises(ConfigError, match="~node/source"):
        read_params(FusionNodeParams, dict(source="replay"), prefix="~node/")
