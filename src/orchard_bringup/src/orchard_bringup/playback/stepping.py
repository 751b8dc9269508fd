"""Deterministic playback: the order of publishing and waiting, as a pure schedule.

Played at full speed, the detectors would drop frames depending on the machine's load, and the
same bag would give other detections on another run. Stepping instead publishes the bag's
messages in their recorded order and, before giving a detector anything new, waits until it has
answered the last frame it was given (its output with that frame's stamp). ``schedule`` turns the
message sequence into these actions; the node carries them out:

* Publish(item, trigger): publish a message (and the clock at its bag time); ``trigger`` names
  the detector that answers it (its frame topic) or is None;
* Wait(detector): block until that detector answered its last trigger;
* Settle(detector): a short wall pause before a trigger when that detector was given other
  inputs (camera_info, aligned depth) since its last frame, so they arrive first although they
  travel on other connections.

Two detectors overlap (PCP works on a cloud while YOLO works on the colour image), yet neither
ever sees an input that belongs to a later frame while it works on an earlier one. /tf needs no
wait: the detectors look it up at the frame's stamp, which later transforms do not change.
"""
from collections import Counter, namedtuple

Publish = namedtuple("Publish", "item trigger")
Wait = namedtuple("Wait", "detector")
Settle = namedtuple("Settle", "detector")


def schedule(items, consumers, triggers, topic_of=lambda item: item.topic):
    """Yields Publish / Wait / Settle for ``items`` (in play order).

    consumers: {topic: set of detectors whose output depends on it};
    triggers: {topic: the detector that answers each message of it}.
    """
    pending, fed = set(), set()
    for item in items:
        topic = topic_of(item)
        users = set(consumers.get(topic, ()))
        for d in sorted(users & pending):
            yield Wait(d)
            pending.discard(d)
        detector = triggers.get(topic)
        if detector is None:
            yield Publish(item, None)
            fed |= users
            continue
        if detector in pending:          # a trigger topic nobody else consumes
            yield Wait(detector)
            pending.discard(detector)
        if detector in fed:
            yield Settle(detector)
            fed.discard(detector)
        yield Publish(item, detector)
        pending.add(detector)
    for d in sorted(pending):
        yield Wait(d)


def frame_order(items, stamp_of, is_trigger, bag_time_of, window=0.5):
    """``items`` re-sorted by (stamp, inputs before frames), within a sliding window of bag time.

    A recorder writes a frame's messages in arrival order: realsense-ros bags often hold the
    colour image before its camera_info or aligned depth. Sorted by header stamp, with the
    frame (trigger) messages after the other messages of the same stamp, every detector has its
    inputs when the frame comes (is_trigger may rank: 0 inputs, then 1, 2, ... in that order). ``window`` (s of bag time) bounds how far a message may move, so
    the bag is never loaded whole.
    """
    import heapq
    heap, seq = [], 0
    for item in items:
        t = bag_time_of(item)
        heapq.heappush(heap, (stamp_of(item), int(is_trigger(item)), seq, item))
        seq += 1
        while heap and bag_time_of(heap[0][3]) < t - window:
            yield heapq.heappop(heap)[3]
    while heap:
        yield heapq.heappop(heap)[3]


def answered_only(items, triggers, answered, topic_of, stamp_ns_of, tally=None):
    """``items`` without the frames a detector's live run did not answer.

    A live detector on a busy machine skips frames; a replay of every frame then averages other
    views than the live run did. answered: {detector: set of header stamps (ns) it answered live,
    from the detections the bag recorded beside the frames}; a detector absent from it gets every
    frame. tally (a Counter, optional) counts (detector, "given" | "left_out") per trigger frame.
    """
    tally = tally if tally is not None else Counter()
    for item in items:
        detector = triggers.get(topic_of(item))
        if detector is not None and detector in answered:
            if stamp_ns_of(item) not in answered[detector]:
                tally[(detector, "left_out")] += 1
                continue
            tally[(detector, "given")] += 1
        yield item
