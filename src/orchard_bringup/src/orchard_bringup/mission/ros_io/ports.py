"""The executive's ports on ROS (see mission/executive.py for the interface): flight, scouting,
the camera and the map through orchard_bringup.flight (one implementation with scout_and_map),
/plan_path, /mission/recording and /mission/waypoint, the bag recorder and the fusion service."""
import importlib
import math
import os
import threading
import time

import rospy
from geometry_msgs.msg import PoseStamped
from orchard_msgs.msg import RecordingGate, TreeArray
from orchard_msgs.srv import PlanPath, PlanPathRequest
from std_msgs.msg import Int32
from std_srvs.srv import Trigger

from orchard_mapping import evaluation
from orchard_plumbing import messages

from ...flight import drone, mapping_client, scouting
from ...flight.localisation_report import (finite, fmt, localisation_report, row_direction, scout_plot_args,
                                           trees_of, truth_trees, world_params, write_localisation_outputs)
from ...flight import names
from ...flight.names import GROUND_TRUTH_TREES
from ...flight.scout_params import as_scout_dict
from ...flight.topics import Latest
from ..executive import ScoutResult
from ..geometry import Pose
from ..planning import PlannerUnavailable, PlanReply
from ..perception_health import PerceptionHealth
from ...recording_gate import GATE_TOPIC
from .bag_recorder import gate_message, header_stamp

NAME = "[mission]"
PCP_ANSWERS = "/pcp/detections"     # the contract's detection topics (DESIGN.md)
YOLO_ANSWERS = "/yolo/detections"
FUSION_SAVE = "/tree_fusion/save"
PLANNER_GONE_WAIT = 5.0   # s of wall time: /plan_path missing after it answered once means its node is gone


def _system_state():
    """The master's [publishers, subscribers, services], each [[name, [node, ...]], ...]; None
    when the master cannot say (it is gone)."""
    try:
        code, _, state = rospy.get_master().getSystemState()
    except Exception:
        return None
    return state if code == 1 else None


def _reachable(node, timeout=1.0):
    """Whether node's process answers (getPid): a node that crashed (SIGKILL, a segfault) stays
    registered with the master, its publications and services too, but answers nothing. Not
    rosnode.rosnode_ping: it prints to stderr and leaves the process-wide socket timeout at 3 s."""
    import socket
    import xmlrpc.client
    import rosgraph
    try:
        uri = rosgraph.Master(rospy.get_name()).lookupNode(node)
        previous = socket.getdefaulttimeout()
        socket.setdefaulttimeout(timeout)
        try:
            code, _, _ = xmlrpc.client.ServerProxy(uri).getPid(rospy.get_name())
        finally:
            socket.setdefaulttimeout(previous)
        return code == 1
    except Exception:   # not registered, refused, timed out: not running
        return False


def _any_reachable(nodes):
    return any(_reachable(n) for n in nodes or ())


def _offered(service):
    """Whether a running node offers service now; None when the master cannot say."""
    state = _system_state()
    if state is None:
        return None
    return _any_reachable({name: nodes for name, nodes in state[2]}.get(rospy.resolve_name(service)))


def pose_of(p):
    return Pose(p.position.x, p.position.y, p.position.z, messages.yaw_of(p.orientation))


def stamped(pose, frame="map"):
    m = PoseStamped()
    m.header.frame_id = frame
    m.header.stamp = rospy.Time.now()
    m.pose.position.x, m.pose.position.y, m.pose.position.z = pose.x, pose.y, pose.z
    m.pose.orientation.z = math.sin(0.5 * pose.yaw)
    m.pose.orientation.w = math.cos(0.5 * pose.yaw)
    return m


class RosPorts:
    def __init__(self, params, output, recorder, flight=None):
        """params: the node's node_params.MissionNodeParams."""
        self.p = params
        self.output = output
        self.recorder = recorder
        self.flight = flight or drone.Flight(tolerance=params.tolerance, goal_timeout=params.goal_timeout, name=NAME)
        self.truth_latest = Latest(GROUND_TRUTH_TREES, TreeArray)
        self.pub_recording = rospy.Publisher(GATE_TOPIC, RecordingGate, queue_size=1, latch=True)
        self.pub_waypoint = rospy.Publisher("/mission/waypoint", Int32, queue_size=1, latch=True)
        self.pub_recording.publish(gate_message(False))
        self.pub_waypoint.publish(Int32(-1))
        self._truth_msg = None
        self._home = None
        self._planner_seen = False
        # Perception health, counted from the messages the bag recorder receives anyway.
        self.health = PerceptionHealth({"pcp": (params.pcp_frames_topic, PCP_ANSWERS),
                                        "yolo": (params.yolo_frames_topic, YOLO_ANSWERS)},
                                       params.perception_silence_timeout)
        self._health_lock = threading.Lock()
        self._health_topics = set(self.health.topics())
        recorder.topics.extend(t for t in sorted(self._health_topics) if t not in recorder.topics)
        recorder.observer = self._observe

    # --- set-up ----------------------------------------------------------------------------
    def wait_ready(self):
        rospy.loginfo("%s waiting for the simulator, mapping, localisation and planner", NAME)
        scouting.wait_for_scouting_services(self.flight, self.p.ready_timeout)
        rospy.wait_for_service("/plan_path", timeout=self.p.ready_timeout)
        self._truth_msg = truth_trees(120.0, self.truth_latest)

    def world(self):
        return world_params(self.p.world_param_ns)

    def node_resources(self):
        """({node: CPU seconds}, {node: peak resident MiB}) of every node of this master that runs
        on this machine."""
        import xmlrpc.client

        import rosnode
        from orchard_bringup.mission.node_cpu import cpu_by_node, peak_rss_by_node
        pids = {}
        for name in rosnode.get_node_names():
            try:
                uri = rosnode.get_api_uri(rospy.get_master(), name, skip_cache=True)
                if isinstance(uri, (list, tuple)):       # ros_comm 1.15 gives the master's (code, text, uri)
                    uri = uri[2]
                code, _, pid = xmlrpc.client.ServerProxy(uri).getPid("/mission")
                if code == 1:
                    pids[name] = int(pid)
            except Exception:  # a node gone or on another machine: not counted
                continue
        return cpu_by_node(pids), peak_rss_by_node(pids)

    def truth(self):
        return [{"id": int(t.id), "row": int(t.row), "x": t.position.x, "y": t.position.y, "height": t.height,
                 "trunk_diameter": t.trunk_diameter, "crown_width": t.crown_width}
                for t in self._truth_msg.trees]

    # --- scouting and localisation (orchard_bringup.flight) ---------------------------------
    def scout(self, on_stage):
        sp = scouting.ScoutParams.from_params(as_scout_dict(self.p))
        truths = trees_of(self._truth_msg)
        wall0 = time.time()
        out = scouting.scout(self.flight, sp, self.output, truths, NAME, on_stage=on_stage)
        self.recorder.start()   # subscribed now, before the first hover
        self._home = self.flight.home
        estimates = trees_of(out.loc.trees)
        final = evaluation.evaluate(estimates, truths, sp.match_distance)
        voxels = mapping_client.occupied_voxels(10.0)
        direction = row_direction(estimates)
        report = localisation_report(sp, out, self.flight, truths, estimates, final, direction, None, False,
                                     voxels, rospy.get_time() - out.sim_start, time.time() - wall0, self.world())
        plot_args = scout_plot_args(voxels, estimates, truths, direction, out, sp.lane_pass)
        write_localisation_outputs(self.output, report, estimates, truths, final, plot_args, NAME)
        rospy.loginfo("%s localisation: %d found, %d missed, %d spurious, max deviation %s m", NAME, final.found,
                      final.missed, final.spurious, fmt(final.max_deviation_m))
        return ScoutResult(
            trees=estimates,
            collection_waypoints=[pose_of(p) for p in out.loc.collection_waypoints.poses],
            scouting_waypoints=[pose_of(p) for p in out.scouting_poses],
            lane_waypoints=[pose_of(p) for p in out.lane_poses] if out.lane_flown else [],
            scouting_path=list(out.scouting_trail),
            lane_path=list(out.lane_trail),
            scouting_flown_m=out.scouting_flown, lane_flown_m=out.lane_flown_m, altitude=out.altitude,
            takeoff_time=out.sim_start, localisation=finite(report),
            files={"trees_csv": os.path.join(self.output, "trees.csv"),
                   "localisation": os.path.join(self.output, "localisation.json"),
                   "scout_top_view": os.path.join(self.output, "top_view.png")})

    # --- clock and pose --------------------------------------------------------------------
    def now(self):
        return rospy.get_time()

    def sleep(self, seconds):
        if seconds > 0:
            rospy.sleep(seconds)

    def pose(self):
        o = self.flight.odom
        if o is None:
            raise RuntimeError("no /odom yet")
        return Pose(o[0], o[1], o[2], self.flight.odom_yaw)

    def home(self):
        h = self._home or self.flight.home
        if h is None:
            raise RuntimeError("home unknown: no /odom before take-off")
        return Pose(h[0], h[1], h[2], 0.0)

    # --- planning and flight ---------------------------------------------------------------
    def plan(self, start, goal, planner, time_limit):
        req = PlanPathRequest()
        req.start, req.goal = stamped(start), stamped(goal)
        req.planner, req.time_limit = planner, float(time_limit)
        # Once the planner answered, a missing service is a dead node: a short wait says so.
        wait = PLANNER_GONE_WAIT if self._planner_seen else float(time_limit) + self.p.plan_call_timeout
        try:
            rospy.wait_for_service("/plan_path", timeout=wait)
        except rospy.ROSException as exc:
            raise PlannerUnavailable("/plan_path not available after %.0f s: %s" % (wait, exc))
        try:
            res = rospy.ServiceProxy("/plan_path", PlanPath)(req)
        except rospy.ServiceException as exc:   # the node died during the call
            raise PlannerUnavailable("/plan_path call failed: %s" % exc)
        self._planner_seen = True
        rospy.loginfo("%s plan_path %s (%.1f s): %s", NAME, planner, time_limit,
                      res.message or ("%.2f m in %.0f ms" % (res.length, res.planning_time * 1000.0)))
        return PlanReply(bool(res.success), res.message, [pose_of(p.pose) for p in res.path.poses],
                         float(res.length), float(res.planning_time))

    def fly(self, pose, speed, tolerance, pitch):
        return self.flight.fly(pose.x, pose.y, pose.z, pose.yaw, pitch, speed, tolerance)

    def camera(self, on):
        try:
            drone.enable_camera(on)
        except rospy.ServiceException as exc:
            rospy.logwarn("%s camera/enable %s failed: %s", NAME, on, exc)

    def recording(self, on, tree_id):
        gate = gate_message(on, tree_id)
        self.recorder.set_recording(on, gate=gate)
        self.pub_waypoint.publish(Int32(gate.tree_id))
        self.pub_recording.publish(gate)

    def land(self):
        return drone.land()

    # --- perception health -----------------------------------------------------------------
    def _observe(self, topic, msg, recording):
        if topic in self._health_topics:
            with self._health_lock:
                self.health.on_message(topic, header_stamp(msg), recording, time.time(), rospy.get_time())

    def _answer_publishers(self):
        """{method: whether a node publishes its answers now}; None when the master cannot say."""
        state = _system_state()
        if state is None:
            return None
        publishers = {topic: nodes for topic, nodes in state[0]}
        return {name: _any_reachable(publishers.get(m.answer_topic)) for name, m in self.health.methods.items()}

    def perception_check(self):
        alive = self._answer_publishers()
        with self._health_lock:
            return self.health.check(time.time(), rospy.get_time(), alive)

    def perception_summary(self):
        with self._health_lock:
            return self.health.summary()

    # --- outputs ---------------------------------------------------------------------------
    def save_map(self, path):
        try:
            return mapping_client.save_map(path, NAME)
        except (rospy.ServiceException, rospy.ROSException) as exc:   # the mapping node is gone
            rospy.logerr("%s map not saved to %s: %s", NAME, path, exc)
            return False

    def mapping_alive(self):
        """Whether a node still offers the mapping node's save_map service (None: the master cannot say)."""
        return _offered(names.SAVE_MAP)

    def fusion_alive(self):
        """Whether tree_fusion still offers its save service (None: the master cannot say)."""
        return _offered(FUSION_SAVE)

    def recording_halt(self):
        return self.recorder.halted()

    def save_fusion(self, timeout):
        try:
            rospy.wait_for_service(FUSION_SAVE, timeout=max(timeout, 0.1))
        except rospy.ROSException:
            return None, "service %s not available after %.0f s" % (FUSION_SAVE, timeout)
        try:
            res = rospy.ServiceProxy(FUSION_SAVE, Trigger)()
            return res.success, res.message
        except rospy.ServiceException as exc:
            return False, "%s failed: %s" % (FUSION_SAVE, exc)

    def write_report(self, output):
        try:
            report = importlib.import_module("orchard_bringup.report")
            write = report.write_report
        except (ImportError, AttributeError) as exc:
            rospy.logerr("%s report not written: orchard_bringup.report.write_report is not importable (%s)",
                         NAME, exc)
            return False, "orchard_bringup.report.write_report not importable: %s" % exc
        try:
            write(output)
            return True, os.path.join(output, "report.md")
        except Exception as exc:  # the report's fault must not lose mission.json
            rospy.logerr("%s write_report(%s) failed: %s: %s", NAME, output, type(exc).__name__, exc)
            return False, "write_report failed: %s: %s" % (type(exc).__name__, exc)

    def close_bag(self):
        return self.recorder.close()

    def collisions(self):
        return self.flight.collisions

    def flown(self):
        return self.flight.flown

    def trail(self):
        return list(self.flight.trail)

    def voxels(self):
        return mapping_client.occupied_voxels(5.0)

    def stopping(self):
        return rospy.is_shutdown()
