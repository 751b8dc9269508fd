"""One pass of deterministic playback over bag messages: stepping.schedule carried out (ROS-free).

Items are (topic, message, bag time s) as rosbag reads them. ``StepPlayer.play`` publishes them
through a port (the ROS side: ``is_shutdown()``, ``publish_clock(t)``, ``publish_static(transforms)``,
``publish(topic, msg)``), decompresses compressed images to raw ones, tells the AnswerTracker which
frame each detector now owes, and waits for the answers where the schedule says so.
"""
import time

from ..recording_gate import GATE_TOPIC
from .bag_inspection import TF_STATIC_TOPIC
from .decompress import DecodeError, decode, image_msg
from .errors import PlaybackError
from .layout import LATCHED_TOPICS, MAPPER
from .stepping import Settle, Wait, answered_only, frame_order, schedule


def bag_items(bag, topics):
    """(topic, message, bag time s) of ``topics`` of an open rosbag.Bag, in bag order."""
    return ((topic, msg, t.to_sec()) for topic, msg, t in bag.read_messages(topics=topics))


def stamp_of(item):
    """Header stamp of a (topic, msg, bag time) item; the first transform's for tf; its bag time
    without a header. A zero stamp (a static transform, valid at every time) sorts first."""
    _, msg, t = item
    header = getattr(msg, "header", None)
    if header is None and getattr(msg, "transforms", None):
        header = msg.transforms[0].header
    return header.stamp.to_sec() if header is not None else t


def ordered_items(items, triggers, reorder_window, answered=None, tally=None, consumers=None):
    """``items`` in stepping.frame_order; with ``answered`` ({detector: stamps ns}) only the frames
    each detector's live run answered (stepping.answered_only, counted in ``tally``). consumers
    ({topic: detectors}): a frame that is also another detector's input (the aligned depth: PCP's
    frame, YOLO's depth) plays before that detector's frame of the same stamp."""
    consumers = consumers or {}

    def rank(item):
        detector = triggers.get(item[0])
        if detector is None:
            return 0
        return 1 if consumers.get(item[0], set()) - {detector} else 2
    items = frame_order(items, stamp_of=stamp_of, is_trigger=rank,
                        bag_time_of=lambda it: it[2], window=reorder_window)
    if answered is not None:
        items = answered_only(items, triggers, answered, topic_of=lambda it: it[0],
                              stamp_ns_of=lambda it: it[1].header.stamp.to_nsec(), tally=tally)
    return items


class StepPlayer:
    """Carries out stepping.schedule on a port. decoders: {bag topic: raw topic} of the compressed
    streams; image_class: sensor_msgs/Image; settle, state_settle: s wall (PlaybackConfig)."""

    def __init__(self, port, tracker, decoders, image_class, settle, state_settle, log, sleep=time.sleep):
        self.port, self.tracker, self.decoders, self.image_class = port, tracker, decoders, image_class
        self.settle, self.state_settle = settle, state_settle
        self.log, self.sleep = log, sleep

    def play(self, items, consumers, triggers, route):
        """Plays ``items``; route(bag topic) -> published topic. Returns the detector frames given
        (the mapper's clouds not counted)."""
        frames = 0
        for action in schedule(items, consumers, triggers, topic_of=lambda it: it[0]):
            if self.port.is_shutdown():
                raise PlaybackError("shut down during the playback")
            if isinstance(action, Wait):
                self.tracker.wait(action.detector)
            elif isinstance(action, Settle):
                self.sleep(self.settle)
            else:
                frames += self._publish(action, route)
        return frames

    def _publish(self, action, route):
        topic, msg, t = action.item
        self.port.publish_clock(t)
        if topic == TF_STATIC_TOPIC:
            self.port.publish_static(msg.transforms)
            return 0
        out_topic, out_msg = route(topic), msg
        if topic in self.decoders:
            try:
                pixels, encoding = decode(msg.format, msg.data)
            except DecodeError as exc:
                self.log("warn", "%s at %.3f s skipped: %s" % (topic, t, exc))
                return 0
            out_topic, out_msg = self.decoders[topic], image_msg(self.image_class, msg.header, pixels, encoding)
        if action.trigger is not None:
            self.tracker.expect(action.trigger, msg.header.stamp.to_sec())
        self.port.publish(out_topic, out_msg)
        if topic == GATE_TOPIC or topic in LATCHED_TOPICS:
            # State, not a frame: tree_fusion stamps a gate switch with its clock on arrival, and
            # yolo_detector needs /trees/map for the next frame; let them arrive before it comes
            self.sleep(self.state_settle)
        return int(action.trigger is not None and action.trigger != MAPPER)
