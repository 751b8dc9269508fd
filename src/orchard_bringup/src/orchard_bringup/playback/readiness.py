"""What the playback still waits for before its first message: every connection up (ROS-free).

A message published before its reader connected is lost, and the stepping would wait for an
answer that never comes: each detector must read its frame topic (and the mapper its cloud
topic), every played topic must have a reader, every answer topic a publisher, and PCP's
dropped-frames counter must have been heard once.
"""


def still_waiting(frame_topics, played, answer_topics, dropped_heard):
    """Human-readable list of what is not connected yet ([] when ready).

    frame_topics: {published topic: (detector, reader count)} of the frame topics;
    played: {published topic: (reader count, readers needed)} of the played topics (needed: the
    detectors that consume it; a topic two detectors read is ready once both are connected);
    answer_topics: [(topic, publisher count)] of the subscribed answers;
    dropped_heard: whether PCP's /pcp/pcp/dropped arrived.
    """
    waiting = ["%s on %s" % (detector, topic) for topic, (detector, readers) in sorted(frame_topics.items())
               if readers == 0]
    waiting += ["%s of %s" % ("a reader" if needed <= 1 else "%d readers" % needed, topic)
                for topic, (readers, needed) in sorted(played.items()) if readers < max(needed, 1)]
    waiting += ["the publisher of %s" % topic for topic, publishers in answer_topics if publishers == 0]
    if not dropped_heard:
        waiting.append("pcp's /pcp/pcp/dropped")
    return waiting
