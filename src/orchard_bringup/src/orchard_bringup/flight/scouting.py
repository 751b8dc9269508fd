"""The scouting flight (paper sec. 4.1-4.3) both missions fly: scouting waypoints from the
scouting service (eq. 1, boustrophedon), the take-off, the scouting flight with the camera down
while the OctoMap nodelet maps, localisation (the paper's bbox centres and auto), the optional lane
pass and a second localisation."""
import math
import os
from dataclasses import dataclass, field
from typing import Dict, List

import rospy
from geometry_msgs.msg import PoseArray
from orchard_msgs.srv import GetScoutingWaypoints, GetScoutingWaypointsRequest
from sensor_msgs.msg import CameraInfo

from orchard_mapping import evaluation
from orchard_plumbing import messages

from . import drone, names
from .localisation_report import trees_of
from .mapping_client import localise, save_map
from .scout_params import SCOUTING_CLEARANCE
from .topics import Latest


def wait_for_scouting_services(flight, timeout=300.0):
    """Waits for the drone's and the mapping nodes' services and the fly_to action server."""
    for srv in names.SCOUTING_SERVICES:
        rospy.wait_for_service(srv, timeout=timeout)
    if not flight.wait_for_server(timeout):
        raise RuntimeError("no %s action server" % rospy.resolve_name(names.FLY_TO))


@dataclass
class ScoutParams:
    """What scout() needs; the defaults are config/scout_and_map.yaml's and config/scouting.yaml's."""
    field_length: float
    field_width: float
    tallest_tree: float
    clearance: float = SCOUTING_CLEARANCE   # sec. 4.1: h_d - h_tree_max
    fov_horizontal: float = 87.0    # deg; <= 0: from the depth camera_info
    gimbal_angle: float = 90.0      # deg, 90 = down
    margin: float = 0.0
    speed: float = 2.0
    lane_pass: bool = True
    lane_speed: float = 1.0
    settle_time: float = 1.5
    match_distance: float = 0.75

    @classmethod
    def from_params(cls, p):
        """From the checked parameters of scout_params (as_scout_dict): every key is there, with
        its one default stated in scout_params."""
        s = p["scouting"]
        return cls(field_length=float(p["field_length"]), field_width=float(p["field_width"]),
                   tallest_tree=float(p["tallest_tree"]), clearance=float(s["clearance"]),
                   fov_horizontal=float(s["fov_horizontal"]), gimbal_angle=float(s["gimbal_angle"]),
                   margin=float(s["margin"]), speed=float(p["speed"]), lane_pass=bool(p["lane_pass"]),
                   lane_speed=float(p["lane_speed"]), settle_time=float(p["settle_time"]),
                   match_distance=float(p["match_distance"]))


@dataclass
class ScoutOutcome:
    plan: object                    # GetScoutingWaypoints response
    scouting_poses: list
    altitude: float
    fov: float
    loc: object                     # the last LocaliseTrees response
    lane_poses: list
    lane_flown: bool
    stages: Dict[str, dict] = field(default_factory=dict)
    scouting_time: float = 0.0      # sim s
    lane_time: float = 0.0          # sim s
    lane_planned: float = 0.0       # m
    scouting_flown: float = 0.0     # m flown from take-off to the end of scouting
    lane_flown_m: float = 0.0       # m flown during the lane pass
    sim_start: float = 0.0          # sim time of the take-off
    scouting_trail: List[tuple] = field(default_factory=list)   # flown (x, y, z) of the scouting
    lane_trail: List[tuple] = field(default_factory=list)       # flown (x, y, z) of the lane pass


def _evaluate(trees, truths, match_distance, method):
    if truths is None:
        return None
    return dict(evaluation.evaluate(trees_of(trees), truths, match_distance).to_dict(), centre_method=method)


def scout(flight, sp, output, truths=None, name="[flight]", on_stage=None):
    """Take-off, scouting flight, localisation, lane pass, localisation (sec. 4.1-4.3).

    flight: a Flight; sp: ScoutParams; output: folder of map_scouting.bt; truths: TreeXY list (the
    stages are evaluated against it when given); on_stage(name): called as each stage starts.
    Returns a ScoutOutcome; raises RuntimeError when a service refuses.
    """
    stage = on_stage or (lambda s: None)
    fov = _horizontal_fov(sp, name)
    plan = _scouting_plan(sp, fov, name)
    lane_topic = Latest(names.LANE_WAYPOINTS, PoseArray)
    out = _fly_scouting(flight, sp, plan, fov, stage)

    stage("LOCALISING")
    save_map(os.path.join(output, "map_scouting.bt"), name)
    paper = localise("bbox", sp.settle_time, name)
    loc = localise("auto", sp.settle_time, name)
    out.stages["scouting_paper_bbox"] = _evaluate(paper.trees, truths, sp.match_distance, "bbox")
    out.stages["scouting"] = _evaluate(loc.trees, truths, sp.match_distance, "auto")
    lane_msg = lane_topic.wait(30.0, loc.trees.header.stamp)
    out.lane_poses = lane_msg.poses if lane_msg else []

    if sp.lane_pass and out.lane_poses:
        stage("LANE_PASS")
        _fly_lane_pass(flight, sp, out)
        stage("LOCALISING")
        loc = localise("auto", sp.settle_time, name)
        out.stages["lane_pass"] = _evaluate(loc.trees, truths, sp.match_distance, "auto")
    out.loc = loc
    if truths is None:
        out.stages = {}
    return out


def _horizontal_fov(sp, name):
    """sp.fov_horizontal (deg), or from the depth camera_info when it is <= 0."""
    if sp.fov_horizontal > 0.0:
        return sp.fov_horizontal
    info = rospy.wait_for_message(names.DEPTH_CAMERA_INFO, CameraInfo, timeout=120.0)
    fov = math.degrees(2.0 * math.atan(info.width / (2.0 * info.K[0])))
    rospy.loginfo("%s FoV_h %.1f deg from %s (%dx%d)", name, fov, rospy.resolve_name(names.DEPTH_CAMERA_INFO),
                  info.width, info.height)
    return fov


def _scouting_plan(sp, fov, name):
    """The scouting service's waypoints (eq. 1, boustrophedon); RuntimeError when it refuses."""
    req = GetScoutingWaypointsRequest()
    req.field_length = sp.field_length
    req.field_width = sp.field_width
    req.tallest_tree = sp.tallest_tree
    req.clearance = sp.clearance
    req.fov_horizontal = fov
    req.gimbal_angle = sp.gimbal_angle
    req.margin = sp.margin
    plan = rospy.ServiceProxy(names.SCOUTING_WAYPOINTS, GetScoutingWaypoints)(req)
    if not plan.success:
        raise RuntimeError("scouting waypoints refused: %s" % plan.message)
    rospy.loginfo("%s scouting plan: %s", name, plan.message)
    return plan


def _fly_scouting(flight, sp, plan, fov, stage):
    """Take-off and the scouting flight; the ScoutOutcome so far."""
    scouting_poses = plan.waypoints.poses
    altitude = scouting_poses[0].position.z
    gimbal = math.radians(sp.gimbal_angle)
    # The camera stays off until it looks down from the scouting altitude: the scouting map is the
    # paper's top view only (a horizontal view at take-off would map the nearest trunks).
    drone.enable_camera(False)
    stage("TAKEOFF")
    took_off, message = drone.take_off()
    if not took_off:
        raise RuntimeError("takeoff failed: %s" % message)
    sim_start = rospy.get_time()
    stage("SCOUTING")
    trail_start = len(flight.trail)
    # Climb above the trees where we are, then go to the first waypoint at scouting altitude.
    if flight.odom is not None:
        flight.fly(flight.odom[0], flight.odom[1], altitude, messages.yaw_of(scouting_poses[0].orientation),
                   gimbal, sp.speed)
    drone.enable_camera(True)
    flight.fly_poses(scouting_poses, gimbal, sp.speed, "scouting")
    out = ScoutOutcome(plan=plan, scouting_poses=scouting_poses, altitude=altitude, fov=fov, loc=None,
                       lane_poses=[], lane_flown=False, sim_start=sim_start)
    out.scouting_time = rospy.get_time() - sim_start
    out.scouting_flown = flight.flown
    out.scouting_trail = list(flight.trail[trail_start:])
    return out


def _fly_lane_pass(flight, sp, out):
    """The lane pass along out.lane_poses; its time, distance and trail into ``out``."""
    t0 = rospy.get_time()
    flown0 = flight.flown
    lane_trail_start = len(flight.trail)
    lane_poses, altitude = out.lane_poses, out.altitude
    first = lane_poses[0]
    # Over the lane start at scouting altitude (above every crown), then straight down: the
    # lanes start half a row spacing outside the rows and beyond their ends.
    flight.fly(first.position.x, first.position.y, altitude, messages.yaw_of(first.orientation), 0.0, sp.speed)
    flight.fly_poses(lane_poses, 0.0, sp.lane_speed, "lane pass")
    last = lane_poses[-1]
    flight.fly(last.position.x, last.position.y, altitude, messages.yaw_of(last.orientation), 0.0, sp.speed)
    out.lane_time = rospy.get_time() - t0
    out.lane_flown_m = flight.flown - flown0
    out.lane_trail = list(flight.trail[lane_trail_start:])
    out.lane_planned = sum(math.dist((a.position.x, a.position.y, a.position.z),
                                     (b.position.x, b.position.y, b.position.z))
                           for a, b in zip(lane_poses, lane_poses[1:]))
    out.lane_flown = True
