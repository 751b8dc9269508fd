"""What a rosbag holds: topics, types, message counts, time span and the tf tree it records.

``inspect_bag(path)`` opens the bag with the rosbag API (no master needed) and raises
PlaybackError with the cause named for a missing, empty, unindexed, truncated or corrupt file, so
the user learns what is wrong before anything is played or written. ``verify=True`` also reads
every message once: a bag whose index survived but whose chunks were cut fails here, not halfway
through the playback.
"""
import os
from dataclasses import dataclass, field
from typing import Dict, Set, Tuple

from .errors import PlaybackError, reindex_hint

TF_TOPIC = "/tf"
TF_STATIC_TOPIC = "/tf_static"
# tf messages read to learn the frame tree: enough for every publisher to have spoken once.
TF_SAMPLE = 200
# Accelerometer samples read for gravity (imu_gravity.py): the first 2 s at the D435i's 200 Hz.
ACCEL_SAMPLE = 400
IMU_TYPE = "sensor_msgs/Imu"


@dataclass
class TopicInfo:
    msg_type: str
    count: int
    frequency: float = None   # Hz as rosbag estimates it; None for one message


@dataclass
class BagInfo:
    path: str
    topics: Dict[str, TopicInfo]
    start: float                  # s, bag time of the first message
    end: float                    # s, bag time of the last message
    tf_edges: Set[Tuple[str, str]] = field(default_factory=set)      # (parent, child) on /tf
    static_edges: Set[Tuple[str, str]] = field(default_factory=set)  # (parent, child) on /tf_static
    frame_ids: Dict[str, str] = field(default_factory=dict)        # header.frame_id of each topic's first message
    # the first ACCEL_SAMPLE linear accelerations of each .../accel/sample Imu topic, (x, y, z) m/s^2
    accel: Dict[str, list] = field(default_factory=dict)
    verified: bool = False        # every message was read back

    @property
    def duration(self):
        return self.end - self.start

    @property
    def message_count(self):
        return sum(t.count for t in self.topics.values())

    def has(self, topic):
        return topic in self.topics and self.topics[topic].count > 0

    def type_of(self, topic):
        return self.topics[topic].msg_type if topic in self.topics else None

    def frames(self):
        edges = self.tf_edges | self.static_edges
        return {f for e in edges for f in e}

    def connected(self, a, b):
        """True when the recorded tf tree links frames a and b (in either direction)."""
        adjacency = {}
        for p, c in self.tf_edges | self.static_edges:
            adjacency.setdefault(p, set()).add(c)
            adjacency.setdefault(c, set()).add(p)
        seen, todo = {a}, [a]
        while todo:
            f = todo.pop()
            if f == b:
                return True
            for g in adjacency.get(f, ()):
                if g not in seen:
                    seen.add(g)
                    todo.append(g)
        return False

    def summary(self):
        """A plain dict for logs and playback.json."""
        return dict(path=self.path, start=self.start, end=self.end, duration=self.duration,
                    messages=self.message_count, verified=self.verified,
                    topics={k: dict(type=v.msg_type, count=v.count, frequency=v.frequency)
                            for k, v in sorted(self.topics.items())},
                    frame_ids=dict(sorted(self.frame_ids.items())),
                    tf_edges=sorted("%s -> %s" % e for e in self.tf_edges),
                    static_edges=sorted("%s -> %s" % e for e in self.static_edges))


def open_bag(path):
    """rosbag.Bag of ``path`` for reading; PlaybackError naming the cause when it cannot be read."""
    import rosbag
    if not path:
        raise PlaybackError("no bag given (bag:=FILE)")
    if not os.path.exists(path):
        raise PlaybackError("bag %s does not exist" % path)
    if os.path.isdir(path):
        raise PlaybackError("bag %s is a folder, not a .bag file" % path)
    if os.path.getsize(path) == 0:
        raise PlaybackError("bag %s is empty (0 bytes)" % path)
    active = path.endswith(".active")
    try:
        return rosbag.Bag(path, "r")
    except rosbag.ROSBagUnindexedException:
        why = "was still being recorded (.active) or its recorder was killed" if active else \
            "is unindexed: its recording was not closed, or the file was cut"
        raise PlaybackError("bag %s %s" % (path, why), reindex_hint(path))
    except rosbag.ROSBagFormatException as exc:
        raise PlaybackError("bag %s is truncated or corrupt (%s)" % (path, exc), reindex_hint(path))
    except rosbag.ROSBagException as exc:
        raise PlaybackError("bag %s cannot be read: %s" % (path, exc), reindex_hint(path))
    except (OSError, ValueError, KeyError, IndexError) as exc:  # bad header fields in a cut file
        raise PlaybackError("bag %s is truncated or not a rosbag (%s: %s)" % (path, type(exc).__name__, exc),
                            reindex_hint(path))


def inspect_bag(path, verify=True):
    """BagInfo of ``path``; PlaybackError when the bag is missing, empty, unindexed or truncated."""
    import genpy
    import rosbag
    bag = open_bag(path)
    try:
        info = bag.get_type_and_topic_info()
        topics = {name: TopicInfo(t.msg_type, int(t.message_count), t.frequency)
                  for name, t in info.topics.items()}
        if not topics or sum(t.count for t in topics.values()) == 0:
            raise PlaybackError("bag %s holds no messages" % path)
        result = BagInfo(path=path, topics=topics, start=bag.get_start_time(), end=bag.get_end_time())
        try:
            _read_tf(bag, result)
            _read_frame_ids(bag, result)
            _read_accel(bag, result)
            if verify:
                n = 0
                for _ in bag.read_messages(raw=True):
                    n += 1
                if n != result.message_count:
                    raise PlaybackError("bag %s is truncated: its index lists %d messages, %d can be read"
                                        % (path, result.message_count, n), reindex_hint(path))
                result.verified = True
        except (rosbag.ROSBagException, genpy.DeserializationError, OSError, ValueError, KeyError,
                IndexError) as exc:   # a cut file, or a message whose bytes are not its type's
            raise PlaybackError("bag %s is truncated or corrupt: reading it failed (%s: %s)"
                                % (path, type(exc).__name__, exc), reindex_hint(path))
        return result
    finally:
        bag.close()


def _read_tf(bag, result):
    for topic, edges in ((TF_TOPIC, result.tf_edges), (TF_STATIC_TOPIC, result.static_edges)):
        if not result.has(topic):
            continue
        for k, (_, msg, _) in enumerate(bag.read_messages(topics=[topic])):
            for t in getattr(msg, "transforms", []):
                edges.add((t.header.frame_id.lstrip("/"), t.child_frame_id.lstrip("/")))
            if k + 1 >= TF_SAMPLE:
                break


def _read_accel(bag, result):
    for topic, t in result.topics.items():
        if t.msg_type != IMU_TYPE or not topic.endswith("accel/sample"):
            continue
        samples = result.accel.setdefault(topic, [])
        for _, msg, _ in bag.read_messages(topics=[topic]):
            a = msg.linear_acceleration
            samples.append((a.x, a.y, a.z))
            if len(samples) >= ACCEL_SAMPLE:
                break


def _read_frame_ids(bag, result):
    for topic in result.topics:
        if topic in (TF_TOPIC, TF_STATIC_TOPIC):
            continue
        for _, msg, _ in bag.read_messages(topics=[topic]):
            header = getattr(msg, "header", None)
            if header is not None and hasattr(header, "frame_id"):
                result.frame_ids[topic] = header.frame_id.lstrip("/")
            break
