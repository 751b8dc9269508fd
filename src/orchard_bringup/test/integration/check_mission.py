#!/usr/bin/env python3
"""Rostest check of mission.test and mission_faults.test: waits for the mission executive to
end (its latched ~state DONE or ABORTED and mission.json saying so), then checks mission.json, the
bag, the map and the recording topics against the parameters:

~output (folder), ~timeout (s, wall), ~expect_skipped (list of tour indices that must be skipped;
[] = every waypoint visited), ~unseen_allowed (int: how many true trees may be seen by no visited
waypoint within ~max_range inside ~hfov_deg; 0 = every tree seen), ~kills ([[N, node], ...]: node
killed with SIGKILL when the N-th recording starts: a crash, dead before the mission's next call), ~expect_stopped (perception methods
mission.json must report stopped; every other method that ran must have answered),
~expect_planner_gone (the tour stopped for a dead planner and the drone flew home over the trees),
~expect_mapping_gone (the tour stopped for a dead mapping node, its waypoints from then on skipped:
when it notices depends on how fast the node goes; home on the planner's last map),
~output_tmpfs_mb (mount a tmpfs of this size on ~output before the mission writes there; needs
root), ~fill_after_hover N and ~fill_leave_mb (fill it when the N-th recording ends, leaving this
much free), ~expect_recording_halted (the recording halted for the full disk, the bag closed whole).
"""
import json
import math
import os
import subprocess
import sys
import time
import unittest

import rosbag
import rospy
import rostest
from orchard_msgs.msg import RecordingGate
from std_msgs.msg import Int32, String

from orchard_bringup.mission.geometry import Pose, trees_covered

CAMERA_TOPICS = ("/camera/color/image_raw", "/camera/depth/image_rect_raw", "/camera/depth/color/points")


class Truth:
    def __init__(self, d):
        self.id, self.x, self.y = d["id"], d["x"], d["y"]


def mount_tmpfs(folder, size_mb):
    """A tmpfs of size_mb on folder, visible to every node (the mount needs root)."""
    os.makedirs(folder, exist_ok=True)
    if os.path.ismount(folder):
        subprocess.run(["umount", "-l", folder], check=False)
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=%dm" % size_mb, "tmpfs", folder],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError("this test mounts a %d MB tmpfs on %s and could not (it needs root): %s"
                           % (size_mb, folder, done.stderr.strip()))


def kill_hard(node):
    """SIGKILL the node's process: a crash, dead at once (rosnode kill asks it to shut down, and a
    node busy on its way out still answered the mission's next call)."""
    import signal
    import xmlrpc.client
    import rosgraph
    uri = rosgraph.Master(rospy.get_name()).lookupNode(node)   # raises naming the node when it is not there
    code, _, pid = xmlrpc.client.ServerProxy(uri).getPid(rospy.get_name())
    if code != 1:
        raise RuntimeError("node %s did not give its pid" % node)
    os.kill(int(pid), signal.SIGKILL)


def fill(folder, leave_mb):
    """Allocates OUTPUT/filler until only leave_mb are free (at once: tmpfs allocates without writing)."""
    st = os.statvfs(folder)
    size = st.f_bavail * st.f_frsize - int(leave_mb * 1024 * 1024)
    fd = os.open(os.path.join(folder, "filler"), os.O_WRONLY | os.O_CREAT, 0o644)
    try:
        os.posix_fallocate(fd, 0, max(size, 1))
    finally:
        os.close(fd)
    st = os.statvfs(folder)
    rospy.loginfo("[check_mission] filled %s: %.1f MB free", folder, st.f_bavail * st.f_frsize / 1048576.0)


class MissionTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not rospy.core.is_initialized():      # check_mission_perception.py runs this class too
            rospy.init_node("check_mission")
        cls.output = rospy.get_param("~output")
        cls.tmpfs_mb = int(rospy.get_param("~output_tmpfs_mb", 0))
        if cls.tmpfs_mb > 0:    # first: the mission writes nothing there before its scouting ends
            mount_tmpfs(cls.output, cls.tmpfs_mb)
        fill_after = int(rospy.get_param("~fill_after_hover", 0))
        fill_leave = float(rospy.get_param("~fill_leave_mb", 0.0))
        cls.expect_halted = bool(rospy.get_param("~expect_recording_halted", False))
        cls.expect_mapping_gone = bool(rospy.get_param("~expect_mapping_gone", False))
        timeout = float(rospy.get_param("~timeout", 1500.0))
        cls.expect_skipped = [int(i) for i in rospy.get_param("~expect_skipped", [])]
        cls.unseen_allowed = int(rospy.get_param("~unseen_allowed", 0))
        cls.max_range = float(rospy.get_param("~max_range", 3.0))
        cls.hfov = float(rospy.get_param("~hfov_deg", 87.0))
        cls.expect_stopped = list(rospy.get_param("~expect_stopped", []))
        cls.expect_planner_gone = bool(rospy.get_param("~expect_planner_gone", False))
        kills = {int(n): str(node) for n, node in rospy.get_param("~kills", [])}
        cls.recording_seen = []
        cls.waypoint_ids = set()

        def on_recording(m):
            cls.recording_seen.append(m)
            hover = sum(1 for r in cls.recording_seen if r.recording)
            if m.recording and hover in kills:
                kill_hard(kills[hover])
                rospy.loginfo("[check_mission] killed %s at hover %d", kills[hover], hover)
            if not m.recording and hover == fill_after and fill_after > 0:
                fill(cls.output, fill_leave)

        rospy.Subscriber("/mission/recording", RecordingGate, on_recording)
        rospy.Subscriber("/mission/waypoint", Int32, lambda m: cls.waypoint_ids.add(m.data))
        states = []
        rospy.Subscriber("/mission/state", String, lambda m: states.append(m.data))
        started = time.time()
        deadline = started + timeout
        path = os.path.join(cls.output, "mission.json")
        cls.mission = None
        while time.time() < deadline and not rospy.is_shutdown():
            if states and states[-1] in ("DONE", "ABORTED") and os.path.isfile(path) \
                    and os.path.getmtime(path) > started:
                with open(path) as f:
                    data = json.load(f)
                if data["mission"]["states"] and data["mission"]["states"][-1] in ("DONE", "ABORTED"):
                    cls.mission = data
                    break
            time.sleep(1.0)
        if cls.mission is not None:
            m = cls.mission["mission"]
            rospy.loginfo("[check_mission] %s", json.dumps({k: m.get(k) for k in (
                "finished", "stopped_in", "reason", "collisions", "skipped_waypoints", "failed_goals", "wall_time_s",
                "sim_time_s", "real_time_factor", "path_length_m", "planning")}))

    @classmethod
    def tearDownClass(cls):
        if cls.tmpfs_mb > 0:
            subprocess.run(["umount", "-l", cls.output], check=False)

    def setUp(self):
        self.assertIsNotNone(self.mission, "the mission did not end (DONE / ABORTED) within the timeout")

    def test_finished_without_collisions(self):
        m = self.mission["mission"]
        self.assertTrue(m["finished"], (m["stopped_in"], m["reason"]))
        if not (self.expect_planner_gone or self.expect_mapping_gone):   # else the tour stopped in PLANNING
            self.assertIsNone(m["stopped_in"])
        self.assertEqual(m["collisions"], 0)
        self.assertEqual(self.mission["mission"]["states"][-1], "DONE")

    def test_waypoints_visited_or_skipped_as_expected(self):
        wps = self.mission["waypoints"]
        self.assertGreater(len(wps), 0)
        if self.expect_mapping_gone:   # visited, then skipped from the first waypoint after the kill noticed
            statuses = [w["status"] for w in wps]
            self.assertIn("skipped", statuses)
            first = statuses.index("skipped")
            self.assertGreaterEqual(first, 2, statuses)   # the kill comes at the second hover
            self.assertEqual(statuses, ["visited"] * first + ["skipped"] * (len(wps) - first))
            for w in wps[first:]:
                self.assertEqual(w["message"], "not tried: the mapping node is gone")
            return
        for w in wps:
            if w["index"] in self.expect_skipped:
                self.assertEqual(w["status"], "skipped", w)
                self.assertTrue(all(not a["success"] for a in w["attempts"]), w)
                if any(a["injected"] for a in w["attempts"]):
                    self.assertIn("GOAL_OUT_OF_BOUNDS", w["message"])
                elif self.expect_mapping_gone:   # not tried once the mapping node died
                    self.assertIn("the mapping node is gone", w["message"])
                else:  # after the planner died: tried once, or not tried
                    self.assertTrue(self.expect_planner_gone, w)
                    self.assertIn("planner", w["message"])
            else:
                self.assertEqual(w["status"], "visited", w)
                self.assertIsNotNone(w["hover"])
                self.assertGreater(w["hover"][1], w["hover"][0])
        self.assertEqual(self.mission["mission"]["skipped_waypoints"], len(self.expect_skipped))

    def test_every_true_tree_seen_from_a_visited_waypoint(self):
        truths = [Truth(t) for t in self.mission["truth"]]
        self.assertEqual(len(truths), self.mission["world"]["trees"])
        self.assertGreater(len(truths), 0)
        visited = [Pose(*w["pose"]) for w in self.mission["waypoints"] if w["status"] == "visited"]
        cover = trees_covered(truths, visited, self.max_range, self.hfov)
        unseen = [i for i, seen in cover.items() if not seen]
        self.assertLessEqual(len(unseen), self.unseen_allowed,
                             "true trees %s: no visited waypoint faces them within %.1f m" % (unseen, self.max_range))

    def test_bag_closed_and_readable_with_camera_messages(self):
        bag_path = os.path.join(self.output, "mission.bag")
        self.assertEqual(self.mission["files"].get("bag"), bag_path)
        self.assertFalse(os.path.exists(bag_path + ".active"))
        with rosbag.Bag(bag_path) as bag:
            topics = bag.get_type_and_topic_info().topics
            for t in CAMERA_TOPICS:
                self.assertIn(t, topics)
                self.assertGreater(topics[t].message_count, 0, t)
            self.assertIn("/tf_static", topics)
            n = sum(1 for _ in bag.read_messages(topics=["/camera/color/camera_info"]))
            self.assertGreater(n, 0)

    def test_map_and_files(self):
        for name in ("map.bt", "mission_top_view.png", "localisation.json", "trees.csv"):
            path = os.path.join(self.output, name)
            if name == "map.bt" and self.expect_mapping_gone:   # its node is gone: nothing saves it
                self.assertFalse(os.path.exists(path), path)
                self.assertNotIn("map", self.mission["files"])
                continue
            self.assertTrue(os.path.isfile(path) and os.path.getsize(path) > 0, path)

    def test_report_written(self):
        """The mission ends with the report: its figures are the mission's, every true tree mapped."""
        for name in ("report.json", "report.md", "report.html", "report_trees.csv", "trees.geojson"):
            path = os.path.join(self.output, name)
            self.assertTrue(os.path.isfile(path) and os.path.getsize(path) > 0, path)
        with open(os.path.join(self.output, "report.json")) as f:
            report = json.load(f)
        m = self.mission["mission"]
        for key in ("finished", "collisions", "skipped_waypoints"):
            self.assertEqual(report["mission"][key], m[key], key)
        loc = report["localisation"]
        self.assertEqual(loc["found"], len(self.mission["truth"]), loc)
        self.assertEqual(loc["spurious"], 0, loc)
        self.assertLessEqual(loc["max_deviation_m"], 0.05, loc)  # the paper's figure (sec. 8)

    def test_recording_topics(self):
        on = [m for m in self.recording_seen if m.recording]
        self.assertTrue(on, "no /mission/recording switch to true")
        self.assertTrue(all(m.header.stamp.to_sec() > 0 for m in on), "a recording switch without a stamp")
        stamps = [m.header.stamp.to_sec() for m in self.recording_seen]
        self.assertEqual(stamps, sorted(stamps), "recording switches out of time order")
        visited_ids = {w["tree_id"] for w in self.mission["waypoints"] if w["status"] == "visited"}
        self.assertTrue(visited_ids <= self.waypoint_ids | {-1}, (visited_ids, self.waypoint_ids))

    def test_perception_methods_answered_or_reported_stopped(self):
        perception = self.mission["mission"].get("perception") or {}
        for method in self.expect_stopped:
            h = perception.get(method) or {}
            self.assertTrue(h.get("stopped"), "%s not reported stopped: %s" % (method, h))
            self.assertIn("stopped answering", " ".join(t for _, t in self.mission["mission"]["events"]))
            self.assertLessEqual(h["frames_answered"], h["frames_sent"])
            with open(os.path.join(self.output, "report.md")) as f:
                self.assertIn("**stopped**", f.read())
        for method, h in perception.items():
            if method not in self.expect_stopped and h.get("ran"):
                self.assertFalse(h["stopped"], "%s reported stopped: %s" % (method, h))
                self.assertGreater(h["frames_answered"], 0, method)

    def test_a_dead_planner_stops_the_tour(self):
        m = self.mission["mission"]
        gone = (m.get("reason") or "").startswith("the planner is gone")
        self.assertEqual(gone, self.expect_planner_gone, m.get("reason"))
        if gone:
            self.assertIn("flying home over the trees at", " ".join(t for _, t in m["events"]))
            self.assertEqual(m["states"][-1], "DONE")

    def test_a_dead_mapping_node_stops_the_tour(self):
        m = self.mission["mission"]
        gone = (m.get("reason") or "").startswith("the mapping node is gone")
        self.assertEqual(gone, self.expect_mapping_gone, m.get("reason"))
        if gone:
            events = " ".join(t for _, t in m["events"])
            self.assertNotIn("flying home over the trees", events)   # the planner flew it home
            self.assertIn("map not saved", events)
            self.assertEqual(m["states"][-1], "DONE")

    def test_a_full_output_disk_halts_the_recording_and_keeps_the_bag(self):
        m = self.mission["mission"]
        halt = m.get("recording")
        self.assertEqual(halt is not None, self.expect_halted, halt)
        if halt is None:
            return
        self.assertIn("the output disk is full", halt["reason"])
        hovers = [w["hover"] for w in self.mission["waypoints"] if w["hover"]]
        self.assertGreaterEqual(halt["at_s"], hovers[0][1])   # the disk was filled after the first hover
        self.assertLessEqual(halt["at_s"], hovers[-1][1] + 1.0)
        self.assertIn("recording halted", " ".join(t for _, t in m["events"]))
        with rosbag.Bag(os.path.join(self.output, "mission.bag")) as bag:   # closed whole (its index read)
            stamps = [msg.header.stamp.to_sec() for _, msg, _ in bag.read_messages(topics=list(CAMERA_TOPICS))]
        self.assertGreater(len(stamps), 0)
        self.assertLessEqual(max(stamps), halt["at_s"])
        with open(os.path.join(self.output, "report.md")) as f:
            self.assertIn("**halted**", f.read())

    def test_paths_and_planning(self):
        m = self.mission["mission"]
        self.assertGreater(m["path_length_m"]["scouting"], 0.0)
        self.assertGreater(m["path_length_m"]["collection"], 0.0)
        self.assertGreater(len(self.mission["paths"]["planned"]), 0)
        self.assertEqual(m["planning"]["planned"], len(self.mission["paths"]["planned"]))
        self.assertTrue(math.isfinite(m["sim_time_s"]) and m["sim_time_s"] > 0)


if __name__ == "__main__":
    rostest.rosrun("orchard_bringup", "check_mission", MissionTest, sys.argv)
