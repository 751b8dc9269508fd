"""Records the RGB-D topics of the data-collection hovers into a rosbag (ROS-side).

Messages arrive as rospy.AnyMsg (no deserialisation; create the node's typed subscribers first) and are written raw only while recording is
on; latched topics (/tf_static, ground truth, /trees/map) are kept and written when the first
hover starts and again when they change. The bag is written as NAME.active and renamed to NAME
by close(), which a shutdown hook calls too: a Ctrl-C leaves a closed, readable bag.

The recording gate (/mission/recording, orchard_msgs/RecordingGate, stamped at the switch) is
written into the bag by the recorder itself at each switch (playback replays it, and tree_fusion
compares its stamp with each frame's, so the same frames count as live); recording goes on for a
short tail after the gate closes, so a frame stamped inside the gate but delivered late is kept.
The live detections (ANSWERS) are written whenever the bag is open; the last second of tf, odometry
and camera_info before each hover (PREROLL_TOPICS) is written when its recording starts.

A full output disk (output_space.OutputSpace below its margin, or a write failing for want of space)
halts the recording for good: the bag is closed at once with what it holds, and halted() says why
and when; the mission flies on, its perception answering live.
"""
import collections
import os
import struct
import threading

import rosbag
import rospy
from orchard_msgs.msg import RecordingGate
from orchard_plumbing import atomic_io

from ...recording_gate import GATE_TOPIC
from ..output_space import disk_fault

DEFAULT_TOPICS = ["/camera/color/image_raw", "/camera/color/camera_info", "/camera/depth/image_rect_raw",
                  "/camera/depth/camera_info", "/camera/aligned_depth_to_color/image_raw",
                  "/camera/depth/color/points", "/tf", "/tf_static", "/odom", "/sim/ground_truth/frame",
                  "/sim/ground_truth/trees", "/trees/map",
                  # the live detections, beside the frames they answer (playback does not replay them)
                  "/pcp/detections", "/yolo/detections"]
LATCHED = {"/tf_static", "/sim/ground_truth/trees", "/trees/map"}
# Written whenever the bag is open: a busy detector answers a hover's last frames long after the
# gate closed, and `playback frames:=answered` reads from them which frames the live run answered.
ANSWERS = {"/pcp/detections", "/yolo/detections"}
# Kept for PREROLL seconds while not recording and written when a hover's recording starts: a
# frame stamped just before the gate opened can arrive after it, and its pose and camera_info
# came before (without them a replay cannot place that frame as the live run did).
PREROLL_TOPICS = {"/tf", "/odom", "/camera/color/camera_info", "/camera/depth/camera_info"}
PREROLL = 1.0   # s of ROS time


def header_stamp(msg):
    """The header stamp (s) of a message whose first field is a std_msgs/Header, also of a
    rospy.AnyMsg (its serialised bytes start with seq, secs, nsecs) without deserialising it."""
    if isinstance(msg, rospy.AnyMsg):
        seq, secs, nsecs = struct.unpack_from("<3I", msg._buff, 0)
        return secs + 1e-9 * nsecs
    return msg.header.stamp.to_sec()


def gate_message(on, tree_id=-1):
    """The gate switch now: stamped, so a subscriber or a replay places it exactly in time."""
    msg = RecordingGate(recording=bool(on), tree_id=int(tree_id) if on else -1)
    msg.header.stamp = rospy.Time.now()
    return msg


COMPRESSIONS = ("none", "lz4", "bz2")


class BagRecorder:
    def __init__(self, path, topics=None, compression="none", space=None):
        """space: an output_space.OutputSpace watching the bag's disk (None: not watched)."""
        if compression not in COMPRESSIONS:
            raise ValueError("bag_compression %r: one of %s" % (compression, ", ".join(COMPRESSIONS)))
        self.compression = compression
        self.path = path
        self.active_path = path + ".active"
        # rosbag writes the file itself (then renamed by close()): refuse a device, FIFO, folder or
        # link there now, as atomic_io does for every other output.
        atomic_io.check_target(self.path)
        atomic_io.check_target(self.active_path)
        # Re-entrant: subscribing to a latched topic the node already receives calls the callback
        # at once, in the subscribing thread.
        self.lock = threading.RLock()
        self.bag = None
        self.recording = False
        self.tail_until = rospy.Time(0)
        self.counts = {}
        self.latched = {}
        self.closed = False
        self.preroll = collections.deque()   # (ROS time received, topic, msg) while not recording
        self.topics = list(topics or DEFAULT_TOPICS)
        self.subs = []
        self.observer = None   # observer(topic, msg, recording): sees every message (perception health)
        self.space = space
        self.halt = None       # why and when the recording halted for good (a full disk), or None

    def start(self):
        """Subscribes (once). Call it after the node's typed waits on these topics (camera_info at
        scouting): rospy gives every later subscriber of a topic in the node the first one's class."""
        with self.lock:
            if not self.subs and not self.closed:
                self.subs = [rospy.Subscriber(t, rospy.AnyMsg, self._cb, callback_args=t, queue_size=20)
                             for t in self.topics]

    def _write(self, topic, msg):
        # rospy shares one subscription per topic and node: where the node subscribed to a topic
        # with its type first (/odom, ground truth), the messages come deserialised.
        if self.bag is None:   # halted while these messages were being written
            return
        reason = self.space.check() if self.space is not None else None
        if reason:
            self._halt(reason)
            return
        try:
            if isinstance(msg, rospy.AnyMsg):
                header = getattr(msg, "_connection_header", None) or {}
                kind, md5 = header.get("type"), header.get("md5sum")
                if not kind or not md5:
                    return
                self.bag.write(topic, (kind, msg._buff, md5, None), rospy.Time.now(), raw=True)
            else:
                self.bag.write(topic, msg, rospy.Time.now())
            self.counts[topic] = self.counts.get(topic, 0) + 1
        except Exception as exc:  # one bad message must not stop the recording; a full disk does
            fault = disk_fault(exc)
            if fault is not None:
                self._halt("writing %s failed: %s" % (self.active_path, fault))
            else:
                rospy.logwarn_throttle(5.0, "[mission] bag: %s not written: %s" % (topic, exc))

    def _cb(self, msg, topic):
        if self.observer is not None:
            try:
                self.observer(topic, msg, self.recording)
            except Exception as exc:  # the observer's fault must not stop the recording
                rospy.logwarn_throttle(5.0, "[mission] perception health: %s not counted: %s" % (topic, exc))
        with self.lock:
            if topic in LATCHED:
                self.latched[topic] = msg
                if self.bag is not None:
                    self._write(topic, msg)
            elif self.halt is not None:
                return
            elif self.bag is not None and (self.recording or topic in ANSWERS or rospy.Time.now() <= self.tail_until):
                self._write(topic, msg)
            elif topic in PREROLL_TOPICS:
                now = rospy.Time.now()
                self.preroll.append((now, topic, msg))
                while self.preroll and self.preroll[0][0] < now - rospy.Duration(PREROLL):
                    self.preroll.popleft()

    def set_recording(self, on, tail=0.5, gate=None):
        """Gate on: open the bag (once) and record, then write the gate (``gate``: the
        RecordingGate published, default one stamped now). Off: write the gate, record `tail` s
        (ROS time) more."""
        self.start()
        with self.lock:
            if self.closed:
                return
            if on and self.space is not None and self.halt is None:   # no hover records on a full disk
                reason = self.space.check_now()
                if reason:
                    self._halt(reason)
            if self.halt is not None:   # the gate still switches (the observer counts by it); nothing is written
                self.recording = bool(on)
                return
            if on and self.bag is None:
                os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
                self.bag = rosbag.Bag(self.active_path, "w", compression=self.compression)
                for topic, msg in self.latched.items():
                    self._write(topic, msg)
            if on and not self.recording:
                for _, topic, msg in self.preroll:
                    self._write(topic, msg)
                self.preroll.clear()
            if self.recording and not on:
                self.tail_until = rospy.Time.now() + rospy.Duration(tail)
            self.recording = bool(on)
            if self.bag is not None:
                self._write(GATE_TOPIC, gate if gate is not None else gate_message(on))

    def _halt(self, reason):
        """Recording stops for good; the bag is closed now with what it holds (caller holds the lock)."""
        if self.halt is not None:
            return
        self.halt = {"reason": reason, "at_s": rospy.get_time(), "messages": sum(self.counts.values()),
                     "bag": None}
        self.halt["bag"] = self._close_bag()
        rospy.logerr("[mission] recording halted: %s; %s. The mission goes on without recording.",
                     reason, self.halt["bag"])

    def _close_bag(self):
        """Closes and renames the open bag; says what became of it."""
        bag, self.bag = self.bag, None
        if bag is None:
            return "no bag had been opened"
        try:
            bag.close()
        except OSError as exc:   # its index did not fit: the messages are there, unindexed
            return "%s not closed whole (%s): `rosbag reindex` recovers its messages" % (self.active_path, exc)
        os.replace(self.active_path, self.path)
        return "%s closed with %d messages" % (self.path, sum(self.counts.values()))

    def halted(self):
        """None, or {reason, at_s (ROS time), messages, bag (what became of it)} once halted."""
        with self.lock:
            return dict(self.halt) if self.halt is not None else None

    def close(self):
        """Closes the bag and renames it; returns the path or None when no closed bag is there.
        Raises OSError naming the bag when it cannot be closed whole (the .active file is kept)."""
        with self.lock:
            self.recording = False
            if self.closed:
                return self.path if os.path.exists(self.path) else None
            self.closed = True
            for s in self.subs:
                s.unregister()
            if self.bag is not None:
                bag, self.bag = self.bag, None
                try:
                    bag.close()
                except OSError as exc:
                    raise OSError(exc.errno, "%s not closed whole (%s): `rosbag reindex` recovers its "
                                  "messages" % (self.active_path, exc.strerror or exc), self.active_path) from exc
                os.replace(self.active_path, self.path)
            return self.path if os.path.exists(self.path) else None
