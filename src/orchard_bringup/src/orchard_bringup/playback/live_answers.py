"""The frames a mission's live detectors answered, read from the detections its bag records.

The mission's recorder writes /pcp/detections and /yolo/detections beside the camera frames they
answer (playback does not replay them). Their header stamps are the stamps of the frames each
live detector answered; ``playback frames:=answered`` gives each detector only those frames.
"""
from .errors import PlaybackError
from .layout import PCP, YOLO

LIVE_ANSWER_TOPICS = {PCP: "/pcp/detections", YOLO: "/yolo/detections"}


def read_live_answers(bag, bag_topics, detectors):
    """{detector: set of header stamps (ns) its live run answered} for ``detectors`` (those the
    playback runs); PlaybackError naming the topic when the bag lacks one."""
    wanted = {d: LIVE_ANSWER_TOPICS[d] for d in sorted(detectors) if d in LIVE_ANSWER_TOPICS}
    missing = [t for t in wanted.values() if t not in bag_topics]
    if missing:
        raise PlaybackError("frames answered: the bag has no %s (the live run's detections a mission bag records); "
                            "play it with frames:=all" % ", ".join(missing))
    answered = {d: set() for d in wanted}
    by_topic = {t: d for d, t in wanted.items()}
    for topic, msg, _ in bag.read_messages(topics=list(by_topic)):
        answered[by_topic[topic]].add(msg.header.stamp.to_nsec())
    return answered
