"""The executive's state machine driven through plain fake ports (no ROS): the nominal mission,
a skipped waypoint, an aborted fly_to, a missing fusion service and report, a shutdown."""
import json
import math
import os

import pytest

from orchard_bringup.mission.config import MissionConfig
from orchard_bringup.mission.executive import MissionExecutive, ScoutResult
from orchard_bringup.mission.geometry import Pose, TreeEstimate
from orchard_bringup.mission.perception_health import PerceptionHealth
from orchard_bringup.mission.planning import PlannerUnavailable, PlanReply


class FakePorts:
    """A drone that teleports; a planner that returns the straight line below `ceiling`."""

    def __init__(self, trees=3, fly_fail_at=(), stop_after_hovers=None, fusion=None, report_ok=True,
                 yolo_dies_after_hovers=None, planner_dies_after_hovers=None, mapper_dies_after_hovers=None,
                 disk_full_after_hovers=None, fusion_dies_after_hovers=None):
        self.t = 0.0
        self.here = Pose(-2.0, 0.0, 0.0)
        self.home_pose = Pose(-2.0, 0.0, 0.0)
        self.trees = [TreeEstimate(i, 1.5 * i, 0.0, 0) for i in range(trees)]
        self.fly_calls = 0
        self.fly_fail_at = set(fly_fail_at)
        self.hovers = []
        self.recording_log = []
        self.stop_after_hovers = stop_after_hovers
        self.fusion = fusion
        self.report_ok = report_ok
        self.landed = False
        self.bag_closed = 0
        self.camera_log = []
        self.trail_pts = []
        self.stop = False
        # Each hover sends one frame to each method; YOLO's node dies when hover yolo_dies_after_hovers starts
        # recording (it answers no frame of that hover).
        self.health = PerceptionHealth({"pcp": ("/depth", "/pcp/detections"), "yolo": ("/rgb", "/yolo/detections")})
        self.yolo_dies_after_hovers = yolo_dies_after_hovers
        self.planner_dies_after_hovers = planner_dies_after_hovers
        self.plan_calls = 0
        self.mapper_dies_after_hovers = mapper_dies_after_hovers
        self.disk_full_after_hovers = disk_full_after_hovers
        self.halt = None
        self.fusion_dies_after_hovers = fusion_dies_after_hovers

    def wait_ready(self): pass
    def world(self): return {"rows": 1, "trees_per_row": len(self.trees)}
    def truth(self): return [{"id": t.id, "row": 0, "x": t.x, "y": t.y} for t in self.trees]

    def scout(self, on_stage):
        for s in ("TAKEOFF", "SCOUTING", "LOCALISING", "LANE_PASS", "LOCALISING"):
            on_stage(s)
        self.here = Pose(-1.0, 2.0, 3.5)
        wps = [Pose(t.x, 2.0, 1.2, -math.pi / 2) for t in self.trees]
        return ScoutResult(trees=list(self.trees), collection_waypoints=wps, scouting_path=[(0, 0, 3.5), (5, 0, 3.5)],
                           scouting_flown_m=5.0, altitude=3.5, takeoff_time=0.0)

    def now(self): return self.t
    def sleep(self, s): self.t += s
    def pose(self): return self.here
    def home(self): return self.home_pose

    def plan(self, start, goal, planner, time_limit):
        self.plan_calls += 1
        if self.planner_dies_after_hovers is not None and len(self.hovers) >= self.planner_dies_after_hovers:
            raise PlannerUnavailable("/plan_path not available after 5 s")
        if goal.z > 10.0:
            return PlanReply(False, "GOAL_OUT_OF_BOUNDS", planning_time=0.001)
        mid = Pose((start.x + goal.x) / 2, (start.y + goal.y) / 2, (start.z + goal.z) / 2, goal.yaw)
        return PlanReply(True, "", [start, mid, goal], math.dist(start.xyz(), goal.xyz()), 0.02)

    def fly(self, pose, speed, tolerance, pitch):
        self.fly_calls += 1
        if self.fly_calls in self.fly_fail_at:
            return False, "collision with tree 1 crown"
        self.t += math.dist(self.here.xyz(), pose.xyz()) / speed
        self.here = Pose(pose.x, pose.y, pose.z, pose.yaw)
        self.trail_pts.append(pose.xyz())
        return True, ""

    def camera(self, on): self.camera_log.append(on)

    def _yolo_alive(self):
        return self.yolo_dies_after_hovers is None or len(self.recording_log) < 2 * self.yolo_dies_after_hovers - 1

    def recording(self, on, tree_id):
        self.recording_log.append((on, tree_id))
        if on:
            for frames, answers, answering in (("/depth", "/pcp/detections", True),
                                               ("/rgb", "/yolo/detections", self._yolo_alive())):
                self.health.on_message(frames, self.t, True, self.t, self.t)
                if answering:
                    self.health.on_message(answers, self.t, True, self.t, self.t)
        if not on:
            self.hovers.append(tree_id)
            if self.stop_after_hovers is not None and len(self.hovers) >= self.stop_after_hovers:
                self.stop = True

    def land(self):
        self.landed = True
        return True, ""

    def save_map(self, path):
        if self.mapping_alive() is False:
            return False
        open(path, "w").write("map")
        return True

    def mapping_alive(self):
        return self.mapper_dies_after_hovers is None or len(self.hovers) < self.mapper_dies_after_hovers

    def fusion_alive(self):
        return self.fusion_dies_after_hovers is None or len(self.hovers) < self.fusion_dies_after_hovers

    def recording_halt(self):
        if self.halt is None and self.disk_full_after_hovers is not None \
                and len(self.hovers) >= self.disk_full_after_hovers:
            self.halt = {"reason": "the output disk is full: 3.0 MB free", "at_s": self.t, "messages": 40,
                         "bag": "/x/mission.bag closed with 40 messages"}
        return self.halt

    def save_fusion(self, timeout):
        return (None, "service /tree_fusion/save not available") if self.fusion is None else self.fusion

    def write_report(self, output):
        return (True, "report.md") if self.report_ok else (False, "orchard_bringup.report not importable")

    def close_bag(self):
        self.bag_closed += 1
        return "/x/mission.bag"

    def perception_check(self):
        return self.health.check(self.t, self.t, {"pcp": True, "yolo": self._yolo_alive()})

    def perception_summary(self): return self.health.summary()
    def collisions(self): return 0
    def flown(self): return float(len(self.trail_pts))
    def trail(self): return list(self.trail_pts)
    def voxels(self): return None
    def stopping(self): return self.stop


def run(tmp_path, ports, **cfg):
    ex = MissionExecutive(MissionConfig.from_dict(cfg), ports, str(tmp_path), log=lambda s: None)
    result = ex.run()
    on_disk = json.load(open(os.path.join(str(tmp_path), "mission.json")))
    return result, on_disk


def test_nominal_mission_visits_every_tree_and_reports(tmp_path):
    ports = FakePorts()
    result, on_disk = run(tmp_path, ports, record_time=2.0, settle_time=0.5)
    m = on_disk["mission"]
    assert m["finished"] and m["stopped_in"] is None and m["reason"] is None
    assert [w["status"] for w in on_disk["waypoints"]] == ["visited"] * 3
    assert sorted(w["tree_id"] for w in on_disk["waypoints"]) == [0, 1, 2]
    for w in on_disk["waypoints"]:
        assert w["hover"][1] - w["hover"][0] == pytest.approx(2.0)
        assert w["planner"] == "RRTConnect" and w["path_length_m"] > 0
    assert ports.recording_log[:2] == [(True, on_disk["waypoints"][0]["tree_id"]), (False, -1)]
    assert ports.landed and ports.bag_closed >= 1
    assert m["states"][-4:] == ["LANDING", "SAVING", "REPORTING", "DONE"]
    assert m["planning"]["segments"] == 4 and m["planning"]["planned"] == 4     # 3 waypoints + home
    assert m["fusion"] == {"saved": False, "available": False, "message": "service /tree_fusion/save not available"}
    assert m["report"]["written"] is True
    assert on_disk["files"]["bag"] == "/x/mission.bag" and os.path.isfile(on_disk["files"]["map"])
    assert os.path.isfile(os.path.join(str(tmp_path), "mission_top_view.png"))
    assert m["path_length_m"]["scouting"] == 5.0 and m["path_length_m"]["collection"] > 0
    assert len(on_disk["paths"]["planned"]) == 4
    # The tour starts at the snake's end nearer to the drone (at x = -1 after scouting).
    assert on_disk["waypoints"][0]["pose"][0] == pytest.approx(0.0)


def test_a_perception_node_that_dies_is_reported_and_the_mission_goes_on(tmp_path):
    ports = FakePorts(yolo_dies_after_hovers=2)
    _, on_disk = run(tmp_path, ports)
    m = on_disk["mission"]
    assert m["finished"] and [w["status"] for w in on_disk["waypoints"]] == ["visited"] * 3
    yolo, pcp = m["perception"]["yolo"], m["perception"]["pcp"]
    assert (yolo["frames_sent"], yolo["frames_answered"], yolo["stopped"]) == (3, 1, True)
    assert yolo["stopped_at_s"] == on_disk["waypoints"][0]["hover"][0]     # its last answer
    assert (pcp["frames_sent"], pcp["frames_answered"], pcp["stopped"]) == (3, 3, False)
    stops = [text for _, text in m["events"] if "stopped answering" in text]
    assert len(stops) == 1 and stops[0].startswith("yolo stopped answering: its node is gone")


def test_a_planner_that_dies_stops_the_tour_and_the_drone_flies_home_over_the_trees(tmp_path):
    ports = FakePorts(trees=4, planner_dies_after_hovers=2)
    _, on_disk = run(tmp_path, ports)
    m = on_disk["mission"]
    assert [w["status"] for w in on_disk["waypoints"]] == ["visited", "visited", "skipped", "skipped"]
    assert on_disk["waypoints"][3]["message"] == "not tried: the planner is gone"
    assert ports.plan_calls == 3                       # two waypoints, then one call: no retries, no plan home
    assert m["stopped_in"] == "PLANNING" and m["reason"].startswith("the planner is gone (planner unavailable")
    events = [text for _, text in m["events"]]
    assert any(t.startswith("flying home over the trees") for t in events)
    assert ports.landed and m["states"][-1] == "DONE" and m["report"]["written"]


def test_a_waypoint_whose_plans_all_fail_is_skipped_and_the_rest_visited(tmp_path):
    ports = FakePorts()
    _, on_disk = run(tmp_path, ports, inject_plan_failure=[1])
    statuses = [w["status"] for w in on_disk["waypoints"]]
    assert statuses == ["visited", "skipped", "visited"]
    skipped = on_disk["waypoints"][1]
    assert len(skipped["attempts"]) == 3 and all(a["injected"] for a in skipped["attempts"])
    assert "GOAL_OUT_OF_BOUNDS" in skipped["message"]
    assert on_disk["mission"]["finished"] and on_disk["mission"]["skipped_waypoints"] == 1
    assert on_disk["mission"]["planning"]["retries"] == 2


def test_one_injected_attempt_is_recovered_by_the_next_planner(tmp_path):
    _, on_disk = run(tmp_path, FakePorts(), inject_plan_failure=[0], inject_plan_failure_attempts=1)
    w = on_disk["waypoints"][0]
    assert w["status"] == "visited" and w["planner"] == "BITstar"


def test_an_aborted_fly_to_is_recorded_and_the_mission_goes_on(tmp_path):
    ports = FakePorts(fly_fail_at={1})
    _, on_disk = run(tmp_path, ports)
    assert [w["status"] for w in on_disk["waypoints"]] == ["failed", "visited", "visited"]
    assert "collision" in on_disk["waypoints"][0]["message"]
    assert on_disk["mission"]["failed_goals"] == 1 and on_disk["mission"]["finished"]


def test_repeated_fly_failures_send_the_drone_home(tmp_path):
    ports = FakePorts(fly_fail_at={1, 2})
    _, on_disk = run(tmp_path, ports, max_consecutive_fly_failures=2)
    assert [w["status"] for w in on_disk["waypoints"]] == ["failed", "failed", "pending"]
    assert ports.landed and on_disk["mission"]["finished"]
    assert any("returning home" in e[1] for e in on_disk["mission"]["events"])


def test_shutdown_leaves_a_partial_mission_json_saying_where(tmp_path):
    ports = FakePorts(stop_after_hovers=1)
    _, on_disk = run(tmp_path, ports)
    m = on_disk["mission"]
    assert not m["finished"] and m["stopped_in"] == "HOVERING" and "shutdown" in m["reason"]
    assert [w["status"] for w in on_disk["waypoints"]] == ["visited", "pending", "pending"]
    assert ports.bag_closed >= 1 and not ports.landed     # no flight after a shutdown


def test_a_fault_in_the_air_lands_the_drone(tmp_path):
    ports = FakePorts()
    ports.trail = lambda: (_ for _ in ()).throw(RuntimeError("odometry lost"))
    _, on_disk = run(tmp_path, ports)
    m = on_disk["mission"]
    assert not m["finished"] and m["stopped_in"] == "LOCALISING" and "odometry lost" in m["reason"]
    assert ports.landed


def test_report_failure_is_recorded_not_fatal(tmp_path):
    _, on_disk = run(tmp_path, FakePorts(report_ok=False, fusion=(True, "perception.json")))
    m = on_disk["mission"]
    assert m["finished"] and m["report"]["written"] is False and "not importable" in m["report"]["message"]
    assert m["fusion"]["saved"] is True


def test_a_sleep_interrupted_by_the_shutdown_is_a_stop_not_a_fault(tmp_path):
    ports = FakePorts()

    def interrupted_sleep(s):
        ports.stop = True
        raise RuntimeError("ROS shutdown request")
    ports.sleep = interrupted_sleep
    _, on_disk = run(tmp_path, ports)
    m = on_disk["mission"]
    assert not m["finished"] and m["stopped_in"] == "HOVERING"
    assert m["reason"].startswith("shutdown requested") and not ports.landed
    assert ports.recording_log == [] and ports.bag_closed >= 1   # interrupted in the settle time


def test_a_mapper_that_dies_stops_the_tour_and_the_drone_flies_home_on_the_last_map(tmp_path):
    ports = FakePorts(trees=4, mapper_dies_after_hovers=2)
    _, on_disk = run(tmp_path, ports)
    m = on_disk["mission"]
    assert [w["status"] for w in on_disk["waypoints"]] == ["visited", "visited", "skipped", "skipped"]
    assert on_disk["waypoints"][2]["message"] == "not tried: the mapping node is gone"
    assert m["stopped_in"] == "PLANNING" and m["reason"].startswith("the mapping node is gone")
    assert ports.plan_calls == 3                       # two waypoints and the planned way home
    events = [text for _, text in m["events"]]
    assert not any(t.startswith("flying home over the trees") for t in events)
    assert any(t.startswith("map not saved") for t in events)
    assert ports.landed and m["finished"] and m["states"][-1] == "DONE" and "map" not in on_disk["files"]


def test_a_full_output_disk_is_said_once_and_the_mission_goes_on(tmp_path):
    ports = FakePorts(trees=3, disk_full_after_hovers=1)
    _, on_disk = run(tmp_path, ports)
    m = on_disk["mission"]
    assert [w["status"] for w in on_disk["waypoints"]] == ["visited"] * 3 and m["finished"]
    halts = [e for e in m["events"] if e[1].startswith("recording halted")]
    assert len(halts) == 1 and "the output disk is full" in halts[0][1] and "closed with 40" in halts[0][1]
    assert halts[0][0] == on_disk["waypoints"][0]["hover"][1]   # said when it was seen, after hover 1
    assert m["recording"]["reason"].startswith("the output disk is full")


def test_a_mission_json_that_cannot_be_written_is_an_event_not_a_crash(tmp_path, monkeypatch):
    from orchard_bringup.mission import record
    def full(path, data):
        raise OSError(28, "cannot write %s: No space left on device" % path)
    monkeypatch.setattr(record, "write_json_atomic", full)
    ex = MissionExecutive(MissionConfig.from_dict({}), FakePorts(), str(tmp_path), log=lambda s: None)
    result = ex.run()
    assert not ex.record_written and not (tmp_path / "mission.json").exists()
    assert result["mission"]["finished"]
    assert any(t.startswith("mission.json not written: cannot write") for _, t in result["mission"]["events"])


def test_a_fusion_node_that_dies_is_said_once_and_the_mission_goes_on(tmp_path):
    ports = FakePorts(trees=3, fusion_dies_after_hovers=1, fusion=(None, "service /tree_fusion/save not available"))
    _, on_disk = run(tmp_path, ports)
    m = on_disk["mission"]
    assert [w["status"] for w in on_disk["waypoints"]] == ["visited"] * 3 and m["finished"]
    gone = [e for e in m["events"] if e[1].startswith("tree_fusion is gone")]
    assert len(gone) == 1 and gone[0][0] == on_disk["waypoints"][0]["hover"][1]
    assert m["fusion"]["available"] is False


def test_a_fusion_node_never_started_is_not_reported_gone(tmp_path):
    ports = FakePorts(trees=2, fusion_dies_after_hovers=0)
    _, on_disk = run(tmp_path, ports)
    assert not any(t.startswith("tree_fusion is gone") for _, t in on_disk["mission"]["events"])
