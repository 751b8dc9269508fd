"""One playback on ROS: perception started, the bag played (mapping pass, then the step or rate
pass), perception stopped. The order and the waiting are the ROS-free core's (step_pass, answers,
readiness, rate_mode); this class wires them to the publishers, subscribers and launches."""
import collections
import os
import subprocess
import time

import rosbag
import rospkg
import rospy
from sensor_msgs.msg import CompressedImage, Image, PointCloud2

from ..answers import AnswerTracker
from ..bag_inspection import TF_STATIC_TOPIC, TF_TOPIC
from ..children import ChildProcesses
from ..decompress import DecodeError, decode, image_msg
from ..errors import PlaybackError
from ..layout import MAPPER
from ..live_answers import read_live_answers
from ..perception_args import MAPPING_OVERLAY, declared_args, launch_commands
from ..rate_mode import rosbag_play_command, wait_until_quiet
from ..readiness import still_waiting
from ..results import frames_summary
from ..step_pass import StepPlayer, bag_items, ordered_items
from .log import log
from .port import RosPort, subscribe_answers
from .services import localise_trees


class Runner:
    """Carries out one playback; every ROS object lives here."""

    def __init__(self, cfg, info, plan):
        self.cfg, self.info, self.plan = cfg, info, plan
        self.tracker = AnswerTracker(cfg.answer_timeout, cfg.max_missed_answers, log, rospy.is_shutdown)
        self.port = RosPort(cfg, plan)
        self.children = ChildProcesses(log)
        self.frames_tally = collections.Counter()   # (detector, given | left_out) with frames answered
        self.answer_subs = subscribe_answers(self.tracker, plan.mapping)
        self.player = StepPlayer(self.port, self.tracker, plan.decode(), Image, cfg.settle, cfg.state_settle, log)

    def run(self):
        """(detector frames stepped or None in rate mode, wall time s of the playing)."""
        self.port.fixed_camera(self.info)
        self.start_perception()
        with rosbag.Bag(self.info.path) as bag:
            self.port.prepare_publishers(bag)
            self.port.publish_clock(self.info.start)
            self.wait_ready()
            t0 = time.time()
            frames = self.step_passes(bag) if self.cfg.step else self.rate_pass()
        return frames, time.time() - t0

    # -- start and stop ------------------------------------------------------------------------
    def start_perception(self):
        """roslaunch perception.launch (and the mapper) with the arguments the bag decided."""
        launch = os.path.join(rospkg.RosPack().get_path("orchard_bringup"), "launch", "perception.launch")
        overlay = None
        if self.plan.mapping and self.cfg.step:
            overlay = self.children.temp_file(MAPPING_OVERLAY, prefix="playback_octomap_", suffix=".yaml")
        commands, undeclared = launch_commands(self.plan, self.cfg, declared_args(launch), overlay)
        if undeclared:
            log("warn", "perception.launch does not declare %s: not passed" % ", ".join(undeclared))
        for cmd in commands:
            self.children.start(cmd)

    def stop_perception(self):
        self.children.stop()

    def wait_ready(self):
        """Until each detector subscribes to its frame topic (and PCP's dropped counter is latched)."""
        need = {self.port.out_topic(t): d for t, d in self.plan.triggers.items()}
        if self.plan.mapping:
            need[self.cfg.mapping_points] = MAPPER
        consumers = {self.port.out_topic(t): len(set(d) - {MAPPER}) for t, d in self.plan.consumers.items()}
        deadline = time.time() + self.cfg.startup_timeout
        while not rospy.is_shutdown():
            # every played topic has a reader (camera_info, aligned depth...) and we hear the answers
            waiting = still_waiting({t: (d, self.port.readers(t)) for t, d in need.items()},
                                    {t: (p.get_num_connections(), consumers.get(t, 1)) for t, p in self.port.pubs.items()},
                                    [(s.name, s.get_num_connections()) for s in self.answer_subs],
                                    self.tracker.pcp_dropped is not None)
            if not waiting:
                break
            if time.time() > deadline:
                raise PlaybackError("perception did not come up within %.0f s (startup_timeout): still waiting for "
                                    "%s" % (self.cfg.startup_timeout, ", ".join(waiting)))
            self.children.check()
            self.port.publish_clock(self.info.start)
            time.sleep(0.2)
        time.sleep(0.5)   # the other ends of the connections finish their handshakes

    # -- step mode -----------------------------------------------------------------------------
    def step_passes(self, bag):
        """The mapping pass (when planned), then every frame to the detectors; frames stepped."""
        if self.plan.mapping:
            self.map_pass(bag)
        answered = None
        if self.cfg.frames == "answered":
            answered = read_live_answers(bag, self.info.topics, set(self.plan.triggers.values()))
            log("info", "frames answered: %s" % ", ".join(
                "%s gets the %d frames its live run answered" % (d, len(s)) for d, s in sorted(answered.items())))
        items = ordered_items(bag_items(bag, self.plan.play_topics), self.plan.triggers, self.cfg.reorder_window,
                              answered, self.frames_tally, self.plan.consumers)
        frames = self.player.play(items, self.plan.consumers, self.plan.triggers, self.port.out_topic)
        if answered is not None:
            log("info", "frames answered: %s" % frames_summary(self.frames_tally))
        self.port.publish_clock(self.info.end + 1.0)   # timers of the fusion see the bag's end
        return frames

    def map_pass(self, bag):
        """Every cloud to the mapper, one at a time, then /trees/map from the final map."""
        cloud = self.plan.pcp_stream.bag_topic
        topics = [t for t in self.plan.play_topics if t in (TF_TOPIC, TF_STATIC_TOPIC)] + [cloud]
        log("info", "mapping pass: %d clouds" % self.info.topics[cloud].count)
        triggers = {cloud: MAPPER}
        items = ordered_items(bag_items(bag, topics), triggers, self.cfg.reorder_window)
        self.player.play(items, {cloud: {MAPPER}}, triggers,
                         lambda topic: self.cfg.mapping_points if topic == cloud else self.port.out_topic(topic))
        res = localise_trees(self.cfg.save_timeout)
        if not res.success:
            log("warn", "tree localisation failed (%s): perception runs without /trees/map" % res.message)
        else:
            log("info", "tree localisation: %s" % res.message)
        time.sleep(0.5)   # the latched /trees/map reaches YOLO and the fusion

    # -- rate mode -----------------------------------------------------------------------------
    def rate_pass(self):
        """rosbag play at cfg.rate, compressed images decoded by a relay; None (no frames stepped)."""
        cmd = rosbag_play_command(self.plan, self.cfg.rate, self.info.path)
        for topic, out in self.plan.decode().items():
            rospy.Subscriber(topic, CompressedImage, self._relay_image, out, queue_size=5, buff_size=2 ** 24)
        relay = None
        if self.plan.mapping:
            relay = rospy.Subscriber(self.port.out_topic(self.plan.pcp_stream.bag_topic), PointCloud2,
                                     lambda m: self.port.mapping_pub.publish(m), queue_size=5)
        log("info", "rate mode (not deterministic): %s" % " ".join(cmd))
        rc = subprocess.call(cmd)
        if rc != 0:
            raise PlaybackError("rosbag play exited with status %d" % rc)
        # Answers of the last frames: wait until none came for a while.
        wait_until_quiet(self.tracker.frame_log.counts, rospy.is_shutdown)
        if relay:
            relay.unregister()
            localise_trees(self.cfg.save_timeout)
        return None

    def _relay_image(self, msg, out):
        try:
            pixels, encoding = decode(msg.format, msg.data)
        except DecodeError as exc:
            rospy.logwarn_throttle(5.0, "[playback] %s skipped: %s" % (out, exc))
            return
        self.port.pubs[out].publish(image_msg(Image, msg.header, pixels, encoding))
