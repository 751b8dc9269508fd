"""Parameters of the scouting flight, shared by nodes/scout_and_map and nodes/mission (their
private namespaces): ``~scouting/*`` (config/scouting.yaml) and the flight keys of
config/scout_and_map.yaml and config/mission.yaml. One default each; the YAML files document the
same values (a unit test keeps them equal). ``as_scout_dict`` hands the checked values to
scouting.ScoutParams.from_params."""
import dataclasses
from dataclasses import dataclass

from orchard_plumbing.params import param

from .names import WORLD_PARAM_NS

# The paper's drone clearance above the tallest crown (sec. 4.1, eq. 1: h_d = h_tree_max + clearance).
SCOUTING_CLEARANCE = 0.5


@dataclass
class ScoutingParams:
    fov_horizontal: float = param(87.0, "deg, FoV_h of the depth camera; <= 0 = from camera/depth/camera_info",
                                  high=180.0, high_open=True)
    gimbal_angle: float = param(90.0, "deg to the horizontal; 90 = straight down", low=0.0, low_open=True,
                                high=90.0)
    clearance: float = param(SCOUTING_CLEARANCE, "m, h_d - h_tree_max", low=0.0, low_open=True, high=100.0)
    margin: float = param(0.0, "m, extra border flown around the field", low=0.0, high=1000.0)


@dataclass
class ScoutFlightParams:
    """The keys scout_and_map and the mission have in common."""
    field_length: float = param(None, "m, the field's M (from the world args)", kind=float, required=True,
                                low=0.0, low_open=True)
    field_width: float = param(None, "m, the field's N (from the world args)", kind=float, required=True,
                               low=0.0, low_open=True)
    tallest_tree: float = param(None, "m, h_tree_max (from the world args)", kind=float, required=True,
                                low=0.0, low_open=True)
    output: str = param("", "folder of the results; '' = the current folder")
    speed: float = param(2.0, "m/s, cruise speed of the scouting goals; 0 = the drone's maximum", low=0.0)
    tolerance: float = param(0.1, "m, fly_to position tolerance; 0 = the drone's default", low=0.0)
    lane_pass: bool = param(True, "after scouting, fly the lanes with the camera horizontal")
    lane_speed: float = param(1.0, "m/s along the lanes", low=0.0, low_open=True)
    settle_time: float = param(1.5, "s of ROS time to wait after a flight before localising", low=0.0)
    goal_timeout: float = param(120.0, "s of wall time, give up on one fly_to goal", low=0.0, low_open=True)
    match_distance: float = param(0.75, "m, an estimate farther from every true stem is spurious", low=0.0,
                                  low_open=True)
    world_param_ns: str = param(WORLD_PARAM_NS, "namespace of the simulator's world args recorded in "
                                "localisation.json; '' = none (a real flight)")
    scouting: ScoutingParams = param(None, "~scouting/*: config/scouting.yaml", kind=ScoutingParams)


@dataclass
class ScoutAndMapParams(ScoutFlightParams):
    """nodes/scout_and_map (config/scout_and_map.yaml)."""
    plot: bool = param(True, "write top_view.png")


def as_scout_dict(params):
    """The checked parameters as the dict scouting.ScoutParams.from_params reads."""
    return dataclasses.asdict(params)
