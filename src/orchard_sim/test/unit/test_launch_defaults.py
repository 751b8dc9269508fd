"""One default per parameter: sim.launch's world args must equal config/world.yaml's values."""
import os
import xml.etree.ElementTree as ET

import yaml

PKG = os.path.join(os.path.dirname(__file__), "..", "..")
WORLD_ARGS = ["rows", "trees_per_row", "row_spacing", "tree_spacing", "row_angle", "missing",
              "height_min", "height_max", "seed", "season", "day", "ground_clutter"]


def launch_defaults(path):
    root = ET.parse(path).getroot()
    return {a.get("name"): a.get("default") for a in root.findall("arg")}


def test_sim_launch_world_args_match_world_yaml():
    with open(os.path.join(PKG, "config", "world.yaml")) as f:
        world = yaml.safe_load(f)
    args = launch_defaults(os.path.join(PKG, "launch", "sim.launch"))
    for name in WORLD_ARGS:
        assert name in args, "sim.launch lacks world arg %s" % name
        assert yaml.safe_load(args[name]) == world[name], name


def test_sim_launch_camera_args_match_camera_yaml():
    with open(os.path.join(PKG, "config", "camera.yaml")) as f:
        camera = yaml.safe_load(f)
    args = launch_defaults(os.path.join(PKG, "launch", "sim.launch"))
    assert int(args["depth_width"]) == camera["depth"]["width"]
    assert int(args["depth_height"]) == camera["depth"]["height"]
    assert int(args["color_width"]) == camera["color"]["width"]
    assert int(args["fps"]) == camera["depth"]["fps"]


def test_every_launch_that_starts_the_simulator_has_the_world_args():
    bringup = os.path.join(PKG, "..", "orchard_bringup", "launch")
    for name in sorted(os.listdir(bringup)):
        args = launch_defaults(os.path.join(bringup, name))
        text = open(os.path.join(bringup, name)).read()
        if "orchard_sim)/launch/sim.launch" in text:
            missing = [a for a in WORLD_ARGS + ["output"] if a not in args]
            assert not missing, "%s lacks world args %s" % (name, missing)
