"""nodes/mission's private parameters (config/mission.yaml documents each): the scouting flight's,
shared with nodes/scout_and_map, the mission's own timeouts and bag settings, and the
`collection` block, parsed by config.MissionConfig."""
from dataclasses import dataclass

from orchard_plumbing.params import param

from ..flight.scout_params import ScoutFlightParams


@dataclass
class MissionNodeParams(ScoutFlightParams):
    ready_timeout: float = param(300.0, "s of wall time to wait for the simulator, mapping and planner",
                                 low=0.0, low_open=True)
    plan_call_timeout: float = param(60.0, "s of wall time a /plan_path call may take beyond its time limit",
                                     low=0.0, low_open=True)
    bag_compression: str = param("lz4", "chunk compression of mission.bag: none | lz4 | bz2 (checked by "
                                 "ros_io.bag_recorder)")
    min_free_space_mb: float = param(200.0, "MB the output disk must keep free: below it the recording halts "
                                     "(the bag closed whole, room left for the mission's other outputs); 0 = "
                                     "unwatched", low=0.0)
    pcp_frames_topic: str = param("/camera/depth/color/points", "PCP's input: the frames it is sent while "
                                  "recording (perception.launch pcp_input)")
    yolo_frames_topic: str = param("/camera/color/image_raw", "YOLO's input: the frames it is sent while recording")
    perception_silence_timeout: float = param(30.0, "s of wall time a perception method may leave the frames "
                                              "sent to it unanswered before it counts as stopped",
                                              low=0.0, low_open=True)
    collection: dict = param({}, "~collection/*: config.MissionConfig")
