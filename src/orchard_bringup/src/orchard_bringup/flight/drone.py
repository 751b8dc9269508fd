"""The flying half of the scout-and-map mission (paper sec. 4.1-4.3), shared by scout_and_map and
orchard_bringup's mission executive: one implementation of

* Flight: /drone/fly_to goals one by one (actionlib), /odom bookkeeping (home, flown distance,
  a decimated trail), /sim/collisions;
* scout(): scouting waypoints from /scouting/get_scouting_waypoints (eq. 1, boustrophedon), the
  take-off, the scouting flight with the camera down while the OctoMap nodelet maps, localisation
  (paper's bbox centres and auto), the optional lane pass and a second localisation;
* write_localisation_outputs(): localisation.json, trees.csv and top_view.png.

ROS-side (rospy, actionlib); the evaluation and plots it calls are ROS-free.
"""
import math
import os
import threading
import time
import warnings
from dataclasses import dataclass, field
from typing import Dict, List

import actionlib
import numpy as np
import rospy
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseArray, PoseStamped
from nav_msgs.msg import Odometry
from orchard_msgs.msg import CollisionEvent, FlyToAction, FlyToGoal, TreeArray
from orchard_msgs.srv import GetScoutingWaypoints, GetScoutingWaypointsRequest, LocaliseTrees, SaveMap
from sensor_msgs.msg import CameraInfo, PointCloud2
from std_srvs.srv import SetBool, Trigger

from orchard_plumbing import messages
from orchard_mapping import evaluation
from orchard_mapping.evaluation import TreeXY
from orchard_mapping.scout_params import SCOUTING_CLEARANCE

SCOUTING_SERVICES = ("/drone/takeoff", "/drone/land", "/camera/enable", "/scouting/get_scouting_waypoints",
                     "/tree_localisation/localise_trees", "/octomap_server/save_map")


def trees_of(msg):
    """The trees of an orchard_msgs/TreeArray as the evaluation takes them."""
    return [TreeXY(id=t.id, x=t.x, y=t.y, row=t.row, height=t.height, crown_width=t.crown_width)
            for t in messages.trees_from_msg(msg)]


def cloud_xyz(msg):
    """(N, 3) float array of a PointCloud2 with float32 x, y, z at offsets 0, 4, 8."""
    n = msg.width * msg.height
    if n == 0:
        return np.zeros((0, 3))
    raw = np.frombuffer(bytes(msg.data), dtype=np.uint8).reshape(n, msg.point_step)
    return raw[:, :12].copy().view(np.float32).reshape(n, 3).astype(float)


class Latest:
    """Keeps the latest message of a (latched) topic; wait() for one newer than a stamp."""

    def __init__(self, topic, cls):
        self.msg = None
        self.cond = threading.Condition()
        self.sub = rospy.Subscriber(topic, cls, self._cb, queue_size=1)

    def _cb(self, msg):
        with self.cond:
            self.msg = msg
            self.cond.notify_all()

    def wait(self, timeout, stamp=None):
        deadline = time.time() + timeout
        with self.cond:
            while not rospy.is_shutdown():
                if self.msg is not None and (stamp is None or self.msg.header.stamp == stamp):
                    return self.msg
                left = deadline - time.time()
                if left <= 0:
                    return None
                self.cond.wait(min(left, 0.2))
        return None

    def close(self):
        self.sub.unregister()


class Flight:
    """fly_to goals one at a time, with the odometry and collisions they cause.

    A plain ActionClient with one goal handle per goal: SimpleActionClient logs an error for every
    late status of the previous goal when goals follow each other this quickly.
    """

    def __init__(self, tolerance=0.1, goal_timeout=120.0, trail_step=0.2, name="[mission_flight]"):
        self.tolerance = float(tolerance)
        self.goal_timeout = float(goal_timeout)
        self.trail_step = float(trail_step)
        self.name = name
        self.client = actionlib.ActionClient("/drone/fly_to", FlyToAction)
        self.lock = threading.Lock()
        self.odom = None
        self.odom_yaw = 0.0
        self.home = None
        self.flown = 0.0
        self.collisions = 0
        self.failed_goals = []
        self.trail = []          # (x, y, z) every trail_step m of flight, for plots
        rospy.Subscriber("/odom", Odometry, self._odom, queue_size=50)
        rospy.Subscriber("/sim/collisions", CollisionEvent, self._collision, queue_size=10)

    def _odom(self, msg):
        p = msg.pose.pose.position
        with self.lock:
            if self.home is None:
                self.home = (p.x, p.y, p.z)
            if self.odom is not None:
                self.flown += math.sqrt((p.x - self.odom[0]) ** 2 + (p.y - self.odom[1]) ** 2
                                        + (p.z - self.odom[2]) ** 2)
            self.odom = (p.x, p.y, p.z)
            self.odom_yaw = messages.yaw_of(msg.pose.pose.orientation)
            if not self.trail or math.dist(self.trail[-1], self.odom) >= self.trail_step:
                self.trail.append(self.odom)

    def _collision(self, msg):
        self.collisions = max(self.collisions, msg.count)

    def wait_for_server(self, timeout):
        return self.client.wait_for_server(rospy.Duration(timeout))

    def fly(self, x, y, z, yaw, pitch, speed, tolerance=None):
        """Flies to (x, y, z, yaw) with the gimbal at pitch (rad, NaN keeps it). Returns (ok, message)."""
        goal = FlyToGoal()
        goal.target = PoseStamped()
        goal.target.header.frame_id = "map"
        goal.target.pose.position.x, goal.target.pose.position.y, goal.target.pose.position.z = x, y, z
        goal.target.pose.orientation.z = math.sin(0.5 * yaw)
        goal.target.pose.orientation.w = math.cos(0.5 * yaw)
        goal.speed = speed
        goal.tolerance = self.tolerance if tolerance is None else float(tolerance)
        goal.gimbal_pitch = pitch
        handle = self.client.send_goal(goal)
        deadline = time.time() + self.goal_timeout
        while (not rospy.is_shutdown() and time.time() < deadline
               and handle.get_comm_state() != actionlib.CommState.DONE):
            time.sleep(0.005)
        done = handle.get_comm_state() == actionlib.CommState.DONE
        state = handle.get_terminal_state() if done else GoalStatus.ACTIVE
        result = handle.get_result() if done else None
        if state != GoalStatus.SUCCEEDED:
            if result:
                message = result.message
            elif rospy.is_shutdown():
                message = "shut down"
            elif not done:
                message = "timed out after %.0f s" % self.goal_timeout
            else:
                message = "no result (state %d)" % state
            self.failed_goals.append("(%.2f, %.2f, %.2f): %s" % (x, y, z, message))
            rospy.logwarn("%s fly_to (%.2f, %.2f, %.2f) failed: %s", self.name, x, y, z, message)
            if not done:
                handle.cancel()
            return False, message
        return True, ""

    def fly_poses(self, poses, pitch, speed, label):
        started = rospy.get_time()
        ok = 0
        for i, pose in enumerate(poses):
            if rospy.is_shutdown():
                break
            ok += self.fly(pose.position.x, pose.position.y, pose.position.z, messages.yaw_of(pose.orientation), pitch,
                           speed)[0]
            if (i + 1) % 25 == 0:
                rospy.loginfo("%s %s: %d / %d waypoints, sim time %.0f s", self.name, label, i + 1, len(poses),
                              rospy.get_time() - started)
        return ok


def final_publisher(topic, msg_class):
    """A latched publisher for a node's last word (its result, its final state), synchronous: a
    queued publisher hands the message to a writer thread, and a node that exits right after
    publishing can lose it (measured under load: 4 of 20 lost queued, 0 of 20 synchronous)."""
    with warnings.catch_warnings():   # rospy warns on queue_size None: here it is the point
        warnings.simplefilter("ignore", SyntaxWarning)
        return rospy.Publisher(topic, msg_class, queue_size=None, latch=True)


def localise(centre_method, settle_time, name="[mission_flight]"):
    rospy.set_param("/tree_localisation/centre_method", centre_method)
    rospy.sleep(float(settle_time))  # the map is published periodically
    res = rospy.ServiceProxy("/tree_localisation/localise_trees", LocaliseTrees)()
    if not res.success:
        raise RuntimeError("localise_trees failed: %s" % res.message)
    rospy.loginfo("%s localised (%s): %s", name, centre_method, res.message)
    return res


def save_map(filename, name="[mission_flight]"):
    saved = rospy.ServiceProxy("/octomap_server/save_map", SaveMap)(filename)
    if not saved.success:
        rospy.logwarn("%s %s", name, saved.message)
    return saved.success


def wait_for_scouting_services(flight, timeout=300.0):
    for srv in SCOUTING_SERVICES:
        rospy.wait_for_service(srv, timeout=timeout)
    if not flight.wait_for_server(timeout):
        raise RuntimeError("no /drone/fly_to action server")


@dataclass
class ScoutParams:
    """What scout() needs; the defaults are config/scout_and_map.yaml's and config/scouting.yaml's."""
    field_length: float
    field_width: float
    tallest_tree: float
    clearance: float = SCOUTING_CLEARANCE   # sec. 4.1: h_d - h_tree_max
    fov_horizontal: float = 87.0    # deg; <= 0: from /camera/depth/camera_info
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


def scout(flight, sp, output, truths=None, name="[mission_flight]", on_stage=None):
    """Take-off, scouting flight, localisation, lane pass, localisation (sec. 4.1-4.3).

    flight: a Flight; sp: ScoutParams; output: folder of map_scouting.bt; truths: TreeXY list (the
    stages are evaluated against it when given); on_stage(name): called as each stage starts.
    Returns a ScoutOutcome; raises RuntimeError when a service refuses.
    """
    stage = on_stage or (lambda s: None)
    fov = sp.fov_horizontal
    if fov <= 0.0:
        info = rospy.wait_for_message("/camera/depth/camera_info", CameraInfo, timeout=120.0)
        fov = math.degrees(2.0 * math.atan(info.width / (2.0 * info.K[0])))
        rospy.loginfo("%s FoV_h %.1f deg from /camera/depth/camera_info (%dx%d)", name, fov, info.width,
                      info.height)
    req = GetScoutingWaypointsRequest()
    req.field_length = sp.field_length
    req.field_width = sp.field_width
    req.tallest_tree = sp.tallest_tree
    req.clearance = sp.clearance
    req.fov_horizontal = fov
    req.gimbal_angle = sp.gimbal_angle
    req.margin = sp.margin
    plan = rospy.ServiceProxy("/scouting/get_scouting_waypoints", GetScoutingWaypoints)(req)
    if not plan.success:
        raise RuntimeError("scouting waypoints refused: %s" % plan.message)
    rospy.loginfo("%s scouting plan: %s", name, plan.message)
    scouting_poses = plan.waypoints.poses
    altitude = scouting_poses[0].position.z
    lane_topic = Latest("/trees/lane_waypoints", PoseArray)

    # The camera stays off until it looks down from the scouting altitude: the scouting map is the
    # paper's top view only (a horizontal view at take-off would map the nearest trunks).
    camera = rospy.ServiceProxy("/camera/enable", SetBool)
    camera(False)
    stage("TAKEOFF")
    takeoff = rospy.ServiceProxy("/drone/takeoff", Trigger)()
    if not takeoff.success:
        raise RuntimeError("takeoff failed: %s" % takeoff.message)
    sim_start = rospy.get_time()
    stage("SCOUTING")
    trail_start = len(flight.trail)
    # Climb above the trees where we are, then go to the first waypoint at scouting altitude.
    if flight.odom is not None:
        flight.fly(flight.odom[0], flight.odom[1], altitude, messages.yaw_of(scouting_poses[0].orientation),
                   math.radians(req.gimbal_angle), sp.speed)
    camera(True)
    flight.fly_poses(scouting_poses, math.radians(req.gimbal_angle), sp.speed, "scouting")
    out = ScoutOutcome(plan=plan, scouting_poses=scouting_poses, altitude=altitude, fov=fov, loc=None,
                       lane_poses=[], lane_flown=False, sim_start=sim_start)
    out.scouting_time = rospy.get_time() - sim_start
    out.scouting_flown = flight.flown
    out.scouting_trail = list(flight.trail[trail_start:])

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
        t0 = rospy.get_time()
        flown0 = flight.flown
        lane_trail_start = len(flight.trail)
        lane_poses = out.lane_poses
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
        stage("LOCALISING")
        loc = localise("auto", sp.settle_time, name)
        out.stages["lane_pass"] = _evaluate(loc.trees, truths, sp.match_distance, "auto")
    out.loc = loc
    if truths is None:
        out.stages = {}
    return out


def row_direction(trees):
    """Row direction (rad) from the rows the localisation gave (first row with 2+ trees)."""
    rows = {}
    for t in trees:
        rows.setdefault(t.row, []).append(t)
    best = None
    for members in rows.values():
        if len(members) >= 2:
            xy = np.array([[t.x, t.y] for t in members])
            xy -= xy.mean(axis=0)
            w, v = np.linalg.eigh(xy.T @ xy)
            d = v[:, -1]
            a = math.atan2(d[1], d[0])
            a = (a + math.pi / 2) % math.pi - math.pi / 2
            if best is None or len(members) > best[0]:
                best = (len(members), a)
    return None if best is None else best[1]


def finite(value):
    """JSON has no NaN: non-finite floats become None, recursively."""
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def fmt(v):
    return "n/a" if v is None else "%.3f" % v


def ground_z_max():
    return (rospy.get_param("/tree_localisation/ground_z", 0.0)
            + rospy.get_param("/tree_localisation/ground_threshold", 0.6))


def write_localisation_outputs(output, report, estimates, truths, final, plot_args=None, name="[mission_flight]"):
    """localisation.json (report), trees.csv and, with plot_args (top_view_png's keyword
    arguments without path and title), top_view.png."""
    evaluation.write_json(os.path.join(output, "localisation.json"), finite(report))
    evaluation.write_trees_csv(os.path.join(output, "trees.csv"), estimates, truths, final)
    if plot_args is not None:
        from orchard_mapping.plot import top_view_png
        try:
            top_view_png(os.path.join(output, "top_view.png"), ground_z_max=ground_z_max(),
                         title="scout and map: %d found, %d missed, %d spurious, max deviation %s m, mean %s m, rows %s"
                               % (final.found, final.missed, final.spurious, fmt(final.max_deviation_m),
                                  fmt(final.mean_deviation_m), "right" if final.rows_correct else "wrong"),
                         **plot_args)
        except Exception as exc:  # a plot must not lose the figures
            rospy.logerr("%s top view not written: %s", name, exc)


def localisation_report(sp, out, flight, truths, estimates, final, direction, map_file, map_saved, voxels,
                        flight_time, wall_time):
    """The localisation.json content (the report's `localisation` keys first, then the extras)."""
    report = final.to_dict()
    report.update({
        "meets_paper": evaluation.meets_paper(final),
        "centre_method": "auto",
        "row_direction_deg": math.degrees(direction) if direction is not None else None,
        "stages": out.stages,
        "world": {k: rospy.get_param("/orchard_sim/world/" + k, None)
                  for k in ("rows", "trees_per_row", "row_spacing", "tree_spacing", "row_angle", "missing",
                            "height_min", "height_max", "seed", "season", "day")},
        "mission": {
            "scouting_waypoints": len(out.scouting_poses), "step_length_m": out.plan.step_length,
            "altitude_m": out.altitude, "fov_horizontal_deg": out.fov,
            "path_length_m": {"scouting": out.plan.path_length, "lane_pass": out.lane_planned},
            "flown_m": flight.flown, "flown_scouting_m": out.scouting_flown,
            "flight_time_s": flight_time, "scouting_time_s": out.scouting_time, "lane_pass_time_s": out.lane_time,
            "wall_time_s": wall_time,
            "real_time_factor": flight_time / wall_time if wall_time > 0 else None,
            "failed_goals": list(flight.failed_goals), "collisions": flight.collisions,
        },
        "map": {"file": map_file if map_saved else None, "occupied_voxels": int(len(voxels))},
        "collection_waypoints": len(out.loc.collection_waypoints.poses),
        "lane_waypoints": len(out.lane_poses),
    })
    report["truth"] = {"trees": len(truths)}
    return report


def scout_plot_args(voxels, estimates, truths, direction, out, lane_pass):
    from orchard_mapping.plot import row_lines_from
    return dict(voxels=voxels, estimates=estimates, truths=truths,
                row_lines=row_lines_from(estimates, direction) if direction is not None else [],
                scouting=[(p.position.x, p.position.y) for p in out.scouting_poses],
                collection=[(p.position.x, p.position.y, messages.yaw_of(p.orientation))
                            for p in out.loc.collection_waypoints.poses],
                lane=[(p.position.x, p.position.y) for p in out.lane_poses] if lane_pass else [])


def occupied_voxels(timeout=10.0):
    """Occupied voxel centres (N, 3) from /octomap_point_cloud_centers (empty when none came).

    Subscribed only for this call: the mapper builds its latched centres for a subscriber that
    connects, and none for a subscription kept between calls, which a large map makes costly."""
    latest = Latest("/octomap_point_cloud_centers", PointCloud2)
    try:
        msg = latest.wait(timeout)
    finally:
        latest.close()
    return cloud_xyz(msg) if msg is not None else np.zeros((0, 3))


def truth_trees(timeout=120.0, latest=None):
    latest = latest or Latest("/sim/ground_truth/trees", TreeArray)
    msg = latest.wait(timeout)
    if msg is None:
        raise RuntimeError("no /sim/ground_truth/trees")
    return msg
