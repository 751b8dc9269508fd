"""The flight client's ROS names: all relative, so they resolve in the node's namespace (the
simulator's global names at the root) and follow a remapping; no module spells a global name."""
import glob
import os
import re

import rosgraph.names
import rospy

from orchard_bringup.flight import localisation_report, mapping_client, names

FLIGHT = os.path.join(os.path.dirname(__file__), "..", "..", "src", "orchard_bringup", "flight")
RESOURCE_NAMES = {k: v for k, v in vars(names).items() if k.isupper() and isinstance(v, str) and k != "WORLD_PARAM_NS"}


def test_every_name_is_relative():
    assert len(RESOURCE_NAMES) >= 13
    for key, name in RESOURCE_NAMES.items():
        assert rosgraph.names.is_legal_name(name) and not name.startswith(("/", "~")), key
    assert set(names.SCOUTING_SERVICES) <= set(RESOURCE_NAMES.values())


def test_at_the_root_they_are_the_simulators_names_and_in_a_namespace_they_move():
    at_root = {rosgraph.names.resolve_name(n, "/mission") for n in RESOURCE_NAMES.values()}
    assert {"/drone/fly_to", "/drone/takeoff", "/camera/enable", "/odom", "/scouting/get_scouting_waypoints",
            "/tree_localisation/localise_trees", "/octomap_server/save_map", "/sim/ground_truth/trees"} <= at_root
    assert rosgraph.names.resolve_name(names.FLY_TO, "/uav1/scout_and_map") == "/uav1/drone/fly_to"


def test_the_localisers_parameters_follow_its_service(monkeypatch):
    remapped = {names.LOCALISE_TREES: "/uav1/trees_node/localise_trees"}
    monkeypatch.setattr(rospy, "resolve_name", lambda name: remapped.get(name, "/" + name))
    assert mapping_client.localiser_param("centre_method") == "/uav1/trees_node/centre_method"


def test_without_a_world_namespace_the_world_is_unknown(monkeypatch):
    def no_server(*args):
        raise AssertionError("the parameter server is not asked")
    monkeypatch.setattr(rospy, "get_param", no_server)
    world = localisation_report.world_params("")
    assert set(world) == set(localisation_report.WORLD_KEYS) and set(world.values()) == {None}


def test_no_flight_module_spells_a_global_name():
    quoted_global = re.compile(r"""["']/[A-Za-z_]""")
    for path in glob.glob(os.path.join(FLIGHT, "*.py")):
        with open(path) as f:
            for number, line in enumerate(f, 1):
                if quoted_global.search(line) and "WORLD_PARAM_NS = " not in line:
                    raise AssertionError("%s:%d: %s" % (os.path.basename(path), number, line.strip()))
