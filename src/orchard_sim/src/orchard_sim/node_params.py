"""sim_node's private parameters: four blocks, each parsed (and checked key by key) by its own
configuration dataclass, and the output folder."""
from dataclasses import dataclass

from orchard_plumbing.params import param


@dataclass
class SimNodeParams:
    world: dict = param({}, "~world/*: world_config.WorldConfig (config/world.yaml)")
    drone: dict = param({}, "~drone/*: drone.DroneConfig (config/drone.yaml)")
    camera: dict = param({}, "~camera/*: camera_model.CameraConfig (config/camera.yaml)")
    sim: dict = param({}, "~sim/*: sim_config.SimConfig (config/sim.yaml)")
    output: str = param("", "folder for ground_truth.json; '' = not written")
