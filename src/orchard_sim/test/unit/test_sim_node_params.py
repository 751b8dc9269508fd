"""sim_node's top-level parameters: the four blocks sim.launch loads and output; a misspelt block is
refused by name (each block's keys are checked by its own configuration dataclass)."""
import pytest

from orchard_plumbing.params import ConfigError, read_params
from orchard_sim.node_params import SimNodeParams
from orchard_sim.world_config import WorldConfig


def test_the_blocks_of_sim_launch_are_known():
    p = read_params(SimNodeParams, dict(world=dict(rows=2), drone={}, camera={}, sim={}, output="/tmp/o"),
                    prefix="~")
    assert WorldConfig.from_dict(p.world).rows == 2 and p.output == "/tmp/o"


def test_a_misspelt_block_is_refused_with_the_known_ones():
    with pytest.raises(ConfigError, match="~wrold.*camera, drone, output, sim, world"):
        read_params(SimNodeParams, dict(wrold=dict(rows=2)), prefix="~")
    with pytest.raises(ConfigError, match="~output"):
        read_params(SimNodeParams, dict(output=3), prefix="~")
