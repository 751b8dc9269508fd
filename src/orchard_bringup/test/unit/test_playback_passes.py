"""The playback node's logic without a master: the answers it waits for, one step pass over a real
bag through a recording port, readiness, the launches' processes, rate mode and the results."""
import collections
import json
import os
import sys
import threading
import time

import numpy as np
import pytest
import rosbag
import rospy
from geometry_msgs.msg import TransformStamped
from orchard_msgs.msg import TreeDetection
from sensor_msgs.msg import Image

from orchard_bringup.playback.answers import AnswerTracker
from orchard_bringup.playback.bag_inspection import inspect_bag
from orchard_bringup.playback.children import ChildProcesses
from orchard_bringup.playback.cli import (EXIT_FAILED, config_values, inspection_doc, parser, plan_line,
                                          plan_playback)
from orchard_bringup.playback.config import PlaybackConfig
from orchard_bringup.playback.decompress import image_msg
from orchard_bringup.playback.errors import PlaybackError
from orchard_bringup.playback.frame_log import FrameLog, detection_records
from orchard_bringup.playback.layout import MAPPER, PCP, YOLO, PlanOptions, make_plan
from orchard_bringup.playback.perception_args import launch_commands
from orchard_bringup.playback.rate_mode import rosbag_play_command, wait_until_quiet
from orchard_bringup.playback.readiness import still_waiting
from orchard_bringup.playback.results import (frames_summary, playback_document, prepare_output, save_and_report,
                                              write_playback_json)
from orchard_bringup.playback.static_tf import StaticTransforms
from orchard_bringup.playback.step_pass import StepPlayer, bag_items, ordered_items, stamp_of
from test_playback_inspection import write_bag


class Logs(list):
    def __call__(self, level, text):
        self.append((level, text))


# -- the command line --------------------------------------------------------------------------
def test_options_override_the_private_parameters_and_inspect_needs_no_output(tmp_path):
    args = parser().parse_args(["--bag", "b.bag", "--step", "false", "--inspect"])
    values = config_values({"bag": "x.bag", "rate": 0.5}, args)
    assert values == {"bag": "b.bag", "rate": 0.5, "step": "false", "output": "-"}
    args = parser().parse_args(["--camera-pitch", "30"])
    assert config_values({"output": "o"}, args) == {"output": "o", "camera_pitch": 30.0}


def test_plan_playback_gives_the_checked_config_the_inspection_and_the_plan(tmp_path):
    bag = write_bag(str(tmp_path / "rs.bag"))
    cfg, info, plan = plan_playback({"bag": bag, "output": str(tmp_path / "out")})
    assert cfg.step and info.message_count == 16 and plan.layout == "realsense"
    doc = inspection_doc(info, plan)
    assert doc["plan"]["pcp_input"] == "depth" and doc["inspection"]["topics"]["/camera/color/image_raw"]["count"] == 3
    assert plan_line(info, plan).startswith("bag %s: 16 messages over 0.2 s, realsense layout; plan {" % bag)
    with pytest.raises(PlaybackError, match="bag is empty"):
        plan_playback({"output": "o"})


# -- answers -----------------------------------------------------------------------------------
def test_a_detector_answer_with_the_pending_stamp_ends_the_wait():
    logs = Logs()
    t = AnswerTracker(answer_timeout=5.0, max_missed_answers=3, log=logs)
    t.expect(YOLO, 10.1)
    t.detections(YOLO, 10.0, [])             # another frame's answer: logged, not the awaited one
    threading.Timer(0.05, t.detections, (YOLO, 10.1, [{"height": 1.0}])).start()
    start = time.time()
    t.wait(YOLO)
    assert time.time() - start < 2.0 and logs == []
    assert t.frame_log.counts() == {YOLO: dict(frames=2, detections=1, missed=0)}
    assert YOLO not in t.pending


def test_a_rise_of_pcps_dropped_counter_answers_its_frame_as_a_miss():
    t = AnswerTracker(answer_timeout=5.0, max_missed_answers=3, log=Logs())
    t.dropped(0)                              # the latched counter: heard, nothing pending
    t.expect(PCP, 10.2)
    t.dropped(1)
    t.wait(PCP)
    assert t.frame_log.missed == {PCP: [10.2]} and t.pcp_dropped == 1


def test_the_mapper_answers_with_the_map_of_the_cloud():
    t = AnswerTracker(answer_timeout=5.0, max_missed_answers=3, log=Logs())
    t.expect(MAPPER, 3.0)
    t.map_updated(3.0)
    t.wait(MAPPER)
    assert t.frame_log.missed == {}


def test_a_wait_for_a_frame_that_was_not_sent_returns_at_once():
    logs = Logs()
    t = AnswerTracker(answer_timeout=5.0, max_missed_answers=3, log=logs)
    start = time.time()
    t.wait(YOLO)                              # the frame was skipped (it did not decode)
    assert time.time() - start < 1.0 and logs == [] and t.frame_log.missed == {}


def test_a_silent_detector_is_missed_then_no_longer_waited_for():
    logs = Logs()
    t = AnswerTracker(answer_timeout=0.1, max_missed_answers=2, log=logs)
    for stamp in (1.0, 2.0):
        t.expect(YOLO, stamp)
        t.wait(YOLO)
    assert t.frame_log.missed == {YOLO: [1.0, 2.0]} and t.disabled == {YOLO}
    assert [lvl for lvl, _ in logs] == ["warn", "warn", "error"]
    assert "gave no answer to the frame at 1.000 s within 0 s (answer_timeout)" in logs[0][1]
    assert "missed 2 frames in a row" in logs[2][1]
    t.expect(YOLO, 3.0)
    start = time.time()
    t.wait(YOLO)                              # disabled: no wait, no miss
    assert time.time() - start < 0.1 and t.frame_log.missed[YOLO] == [1.0, 2.0]


def test_an_answer_resets_the_misses_in_a_row():
    t = AnswerTracker(answer_timeout=0.05, max_missed_answers=2, log=Logs())
    t.expect(PCP, 1.0)
    t.wait(PCP)
    t.expect(PCP, 2.0)
    t.detections(PCP, 2.0, [])
    t.wait(PCP)
    t.expect(PCP, 3.0)
    t.wait(PCP)
    assert t.misses_in_a_row[PCP] == 1 and not t.disabled


def test_shutdown_ends_a_wait():
    t = AnswerTracker(answer_timeout=30.0, max_missed_answers=3, log=Logs(), is_shutdown=lambda: True)
    t.expect(YOLO, 1.0)
    start = time.time()
    t.wait(YOLO)
    assert time.time() - start < 1.0 and t.frame_log.missed == {YOLO: [1.0]}


def test_detection_records_of_tree_detections():
    d = TreeDetection(height=1.23456, width=float("nan"), confidence=0.9, point_count=7, tree_id=3)
    d.position.x, d.box_x_max = 1.0, 10.0
    (r,) = detection_records([d])
    assert r == dict(position=[1.0, 0.0, 0.0], height=1.2346, width=None, confidence=0.9, points=7, tree_id=3,
                     box=[0.0, 0.0, 10.0, 0.0])


# -- one step pass -----------------------------------------------------------------------------
class RecordingPort:
    """Publishes into a list; the detectors answer each frame at once (as perception would)."""

    def __init__(self, tracker, answering=(PCP, YOLO), frame_topics=None):
        self.tracker, self.answering, self.frame_topics = tracker, answering, frame_topics or {}
        self.published, self.clock, self.static = [], [], []

    def is_shutdown(self):
        return False

    def publish_clock(self, t):
        self.clock.append(t)

    def publish_static(self, transforms):
        self.static.append([t.child_frame_id for t in transforms])

    def publish(self, topic, msg):
        self.published.append((topic, msg))
        detector = self.frame_topics.get(topic)
        if detector in self.answering:
            self.tracker.detections(detector, msg.header.stamp.to_sec(), [])


def _step(tmp_path, answered=None, answering=(PCP, YOLO), timeout=5.0, **bag):
    path = write_bag(str(tmp_path / "b.bag"), **bag)
    info = inspect_bag(path)
    plan = make_plan(info, PlanOptions())
    tracker = AnswerTracker(answer_timeout=timeout, max_missed_answers=3, log=Logs())
    frame_topics = {plan.redirects.get(t, t): d for t, d in plan.triggers.items()}
    frame_topics.update({plan.decode()[t]: d for t, d in plan.triggers.items() if t in plan.decode()})
    port = RecordingPort(tracker, answering, frame_topics)
    logs, tally = Logs(), collections.Counter()
    player = StepPlayer(port, tracker, plan.decode(), Image, settle=0.0, state_settle=0.0, log=logs)
    with rosbag.Bag(path) as b:
        items = ordered_items(bag_items(b, plan.play_topics), plan.triggers, 0.5, answered, tally, plan.consumers)
        frames = player.play(items, plan.consumers, plan.triggers, lambda t: plan.redirects.get(t, t))
    return frames, port, tracker, tally, logs


def test_a_step_pass_publishes_every_frame_after_its_inputs_and_counts_the_frames(tmp_path):
    frames, port, tracker, _, _ = _step(tmp_path)
    assert frames == 6                                        # 3 colour + 3 depth frames
    topics = [t for t, _ in port.published]
    assert len(topics) == 15 and "/tf_static" not in topics   # /tf_static goes to publish_static
    assert port.static == [["camera_color_optical_frame", "camera_depth_optical_frame"]]
    first = topics[:5]
    assert first.index("/camera/depth/camera_info") < first.index("/camera/depth/image_rect_raw")
    assert first.index("/camera/color/camera_info") < first.index("/camera/color/image_raw")
    assert port.clock == sorted(port.clock) and port.clock[-1] == pytest.approx(10.2)
    assert tracker.frame_log.counts() == {PCP: dict(frames=3, detections=0, missed=0),
                                          YOLO: dict(frames=3, detections=0, missed=0)}


def test_an_aligned_depth_frame_plays_before_the_colour_frame_of_its_stamp(tmp_path):
    """PCP's frame is YOLO's depth: published first, YOLO meets its own frame's depth."""
    frames, port, tracker, _, _ = _step(tmp_path, skip=("/camera/depth/image_rect_raw", "/camera/depth/camera_info"))
    topics = [t for t, _ in port.published]
    aligned = "/camera/aligned_depth_to_color/image_raw"
    assert frames == 6
    for k in range(3):
        stamp = [t for t, m in port.published if m.header.stamp.to_sec() == pytest.approx(10 + 0.1 * k)
                 and t in (aligned, "/camera/color/image_raw")]
        assert stamp == [aligned, "/camera/color/image_raw"], topics
    assert tracker.frame_log.counts()[PCP]["frames"] == 3 and tracker.frame_log.counts()[YOLO]["missed"] == 0


def test_compressed_colour_is_published_raw_on_the_raw_topic(tmp_path):
    _, port, _, _, _ = _step(tmp_path, color="compressed")
    raw = [m for t, m in port.published if t == "/camera/color/image_raw"]
    assert len(raw) == 3 and raw[0].encoding == "bgr8" and (raw[0].height, raw[0].width) == (48, 64)
    assert raw[0].header.stamp == rospy.Time(10)


def test_frames_answered_gives_a_detector_only_its_live_frames(tmp_path):
    answered = {YOLO: {rospy.Time(10).to_nsec(), rospy.Time(10.2).to_nsec()}}
    frames, port, _, tally, _ = _step(tmp_path, answered=answered)
    assert frames == 5
    assert frames_summary(tally) == {YOLO: dict(given=2, left_out=1)}


def test_a_detector_that_never_answers_is_missed_and_given_up(tmp_path):
    frames, _, tracker, _, _ = _step(tmp_path, answering=(PCP,), timeout=0.05)
    assert frames == 6 and len(tracker.frame_log.missed[YOLO]) == 3 and tracker.disabled == {YOLO}


def test_stamp_of_a_header_a_tf_message_and_a_plain_message():
    tf = TransformStamped()
    tf.header.stamp = rospy.Time(4)

    class Plain:
        pass
    from tf2_msgs.msg import TFMessage
    assert stamp_of(("/tf", TFMessage([tf]), 9.0)) == 4.0
    assert stamp_of(("/img", Image(header=tf.header), 9.0)) == 4.0
    assert stamp_of(("/x", Plain(), 9.0)) == 9.0


def test_image_msg_of_decoded_pixels():
    pixels = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    m = image_msg(Image, Image().header, pixels, "bgr8")
    assert (m.height, m.width, m.step, m.encoding, m.is_bigendian) == (2, 3, 9, "bgr8", 0)
    assert m.data == pixels.tobytes()


def test_static_transforms_keep_the_latest_per_child_frame_sorted():
    def tf(child, x):
        m = TransformStamped()
        m.child_frame_id = child
        m.transform.translation.x = x
        return m
    s = StaticTransforms()
    assert [t.child_frame_id for t in s.merge([tf("b", 1), tf("a", 1)])] == ["a", "b"]
    out = s.merge([tf("b", 2), tf("c", 1)])
    assert [(t.child_frame_id, t.transform.translation.x) for t in out] == [("a", 1), ("b", 2), ("c", 1)]


# -- readiness, launches, rate mode ---------------------------------------------------------------
def test_still_waiting_names_every_missing_connection():
    waiting = still_waiting({"/c/img": (YOLO, 0), "/c/depth": (PCP, 1)},
                            {"/c/img": (0, 1), "/c/info": (0, 1), "/c/depth": (1, 1), "/c/aligned": (1, 2)},
                            [("/pcp/detections", 1), ("/yolo/detections", 0)], dropped_heard=False)
    assert waiting == ["yolo on /c/img", "2 readers of /c/aligned", "a reader of /c/img", "a reader of /c/info",
                       "the publisher of /yolo/detections", "pcp's /pcp/pcp/dropped"]
    assert still_waiting({"/c/img": (YOLO, 1)}, {"/c/img": (1, 1), "/c/aligned": (2, 2)}, [("/yolo/detections", 1)],
                         True) == []


def test_launch_commands_add_the_mapper_when_the_plan_maps(tmp_path):
    cfg = PlaybackConfig(bag="b", output="/o")
    info = inspect_bag(write_bag(str(tmp_path / "m.bag"), tf=True, cloud=True))
    plan = make_plan(info, cfg.plan_options())
    assert plan.mapping
    commands, undeclared = launch_commands(plan, cfg, {"camera", "pcp_input", "output"}, "/tmp/overlay.yaml")
    assert commands == [
        ["roslaunch", "orchard_bringup", "perception.launch", "camera:=camera", "output:=/o", "pcp_input:=cloud"],
        ["roslaunch", "orchard_mapping", "octomap_server.launch", "cloud_topic:=/playback/mapping/points",
         "overlay:=/tmp/overlay.yaml"],
        ["roslaunch", "orchard_mapping", "tree_localisation.launch"]]
    assert undeclared == ["gate", "map_frame", "season", "source"]
    plan.mapping = False
    assert len(launch_commands(plan, cfg, {"camera"})[0]) == 1


def test_children_are_checked_stopped_and_their_temp_files_removed():
    logs = Logs()
    c = ChildProcesses(logs, stop_timeout=5.0)
    path = c.temp_file("publish_period: 0.0\n", prefix="playback_test_", suffix=".yaml")
    assert open(path).read() == "publish_period: 0.0\n"
    c.start([sys.executable, "-c", "import time; time.sleep(60)"])   # --wait: an argument it ignores
    c.check()
    c.start([sys.executable, "-c", "import sys; sys.exit(3)"])
    c.children[-1].wait(timeout=30)
    with pytest.raises(PlaybackError, match="exited with status 3"):
        c.check()
    c.stop()
    assert all(p.poll() is not None for p in c.children) and not os.path.exists(path)
    assert logs[0][0] == "info" and logs[0][1].startswith("starting: %s -c" % sys.executable)


def test_rosbag_play_command_remaps_renamed_topics_but_not_decoded_ones(tmp_path):
    info = inspect_bag(write_bag(str(tmp_path / "c.bag"), color="compressed"))
    plan = make_plan(info, PlanOptions())
    plan.redirects["/camera/color/camera_info"] = "/cam/color/camera_info"
    cmd = rosbag_play_command(plan, 0.2, "/x.bag")
    assert cmd[:7] == ["rosbag", "play", "--clock", "-q", "-r", "0.2", "/x.bag"]
    assert cmd[7:9] == ["/camera/color/camera_info:=/cam/color/camera_info", "--topics"]
    assert cmd[9:] == plan.play_topics


def test_wait_until_quiet_returns_after_quiet_s_without_change():
    seen = iter([1, 2, 2, 2, 2, 2, 2, 2, 2, 2])
    sleeps = []
    wait_until_quiet(lambda: next(seen), lambda: False, quiet_s=1.0, poll_s=0.5, sleep=sleeps.append)
    assert len(sleeps) == 4          # 1, 2 (change), 2, 2: quiet 1.0 s
    wait_until_quiet(lambda: 0, lambda: True, sleep=sleeps.append)
    assert len(sleeps) == 4


# -- results -----------------------------------------------------------------------------------
def _played(tmp_path, **cfg):
    bag = write_bag(str(tmp_path / "rs.bag"))
    cfg, info, plan = plan_playback(dict(bag=bag, output=str(tmp_path / "out"), **cfg))
    log = FrameLog()
    log.add(PCP, 10.0, [dict(height=1.0)])
    log.add(YOLO, 10.0, [])
    return cfg, info, plan, log


def test_playback_json_holds_the_plan_the_config_and_every_answer(tmp_path):
    cfg, info, plan, log = _played(tmp_path)
    doc = playback_document(cfg, info, plan, 2, 1.5, log, collections.Counter({(YOLO, "given"): 1}))
    assert doc["mode"] == "step" and doc["frames_stepped"] == 2 and doc["deterministic"] is True
    assert doc["frames_left_out"] == {YOLO: dict(given=1, left_out=0)} and doc["digest"] == log.digest()
    assert doc["config"]["bag"] == cfg.bag and doc["plan"] == plan.summary() and doc["bag"] == info.summary()
    log.miss(YOLO, 10.1)
    assert playback_document(cfg, info, plan, 2, 1.5, log, collections.Counter())["deterministic"] is False
    logs = Logs()
    prepare_output(cfg.output, logs)
    write_playback_json(cfg, info, plan, 2, 1.5, log, collections.Counter(), logs)
    with open(os.path.join(cfg.output, "playback.json")) as f:
        assert json.load(f)["counts"][PCP] == dict(frames=1, detections=1, missed=0)
    assert logs[-1][1].startswith("played %s in 1.5 s" % info.path)


def test_prepare_output_removes_an_earlier_runs_results(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.json").write_text("{}")
    (out / "mission.bag").write_text("")
    logs = Logs()
    prepare_output(str(out), logs)
    assert not (out / "report.json").exists() and (out / "mission.bag").exists()
    assert logs == [("info", "removed results of an earlier run from %s: report.json" % out)]


def test_save_and_report_exit_status(tmp_path):
    cfg, _, _, _ = _played(tmp_path, report=False)
    os.makedirs(cfg.output)
    logs = Logs()

    def refused():
        raise PlaybackError("/tree_fusion/save failed: no")
    assert save_and_report(cfg, refused, (PlaybackError,), logs) == EXIT_FAILED
    assert logs[-1] == ("error", "/tree_fusion/save failed: no; %s/playback.json holds the detections" % cfg.output)
    assert save_and_report(cfg, lambda: None, (PlaybackError,), logs) == EXIT_FAILED
    assert "perception.json does not exist" in logs[-1][1]

    def save():
        with open(os.path.join(cfg.output, "perception.json"), "w") as f:
            f.write("{}")
    assert save_and_report(cfg, save, (PlaybackError,), logs) == 0
    cfg.report = True
    assert save_and_report(cfg, save, (PlaybackError,), logs) == 0
    assert logs[-1] == ("info", "report written to %s" % cfg.output)
    assert os.path.isfile(os.path.join(cfg.output, "report.json"))
