"""Which perception method keeps answering during the mission, counted from what the mission
records: the frames each method was sent while the recording gate was open (its input topic) and
the answers it published for them (its detections topic, stamped with the frame's stamp).

A method has stopped when its node is gone (no publisher of its answers any more) or when frames
sent to it went unanswered for ``silence_timeout`` seconds of wall time. A live detector may skip
frames when it is busy, so fewer answers than frames is no fault; a silence is. The counts and the
time a method stopped go to mission.json (``mission.perception``) and the report. ROS-free.
"""
from dataclasses import dataclass, field
from typing import Dict, Optional, Set


@dataclass
class MethodHealth:
    input_topic: str
    answer_topic: str
    sent: int = 0
    answered: int = 0
    stamps: Set[float] = field(default_factory=set)   # stamps of the frames sent, not yet answered
    waiting_since_wall: Optional[float] = None        # wall time of the first frame sent after the last answer
    last_answer_sim: Optional[float] = None
    stopped_at_sim: Optional[float] = None
    stopped_reason: str = ""
    seen_running: bool = False                        # its node published its answer topic once

    def summary(self):
        return {"input_topic": self.input_topic, "answer_topic": self.answer_topic, "frames_sent": self.sent,
                "frames_answered": self.answered, "last_answer_s": self.last_answer_sim,
                "stopped": self.stopped_at_sim is not None, "stopped_at_s": self.stopped_at_sim,
                "stopped_reason": self.stopped_reason, "ran": self.seen_running}


class PerceptionHealth:
    def __init__(self, methods, silence_timeout=30.0):
        """methods: {name: (input topic, answer topic)}; silence_timeout: s of wall time."""
        if not silence_timeout > 0.0:
            raise ValueError("perception_silence_timeout must be > 0 s, got %r" % (silence_timeout,))
        self.silence_timeout = float(silence_timeout)
        self.methods: Dict[str, MethodHealth] = {name: MethodHealth(*topics) for name, topics in methods.items()}
        self._by_input = {m.input_topic: name for name, m in self.methods.items()}
        self._by_answer = {m.answer_topic: name for name, m in self.methods.items()}

    def topics(self):
        return sorted(set(self._by_input) | set(self._by_answer))

    def on_message(self, topic, stamp, recording, wall_now, sim_now):
        """A message on one of topics(): a frame (counted while recording) or an answer."""
        name = self._by_input.get(topic)
        if name is not None and recording:
            m = self.methods[name]
            m.sent += 1
            m.stamps.add(round(stamp, 6))
            if m.waiting_since_wall is None:
                m.waiting_since_wall = wall_now
        name = self._by_answer.get(topic)
        if name is not None:
            m = self.methods[name]
            key = round(stamp, 6)
            if key in m.stamps:
                m.stamps.discard(key)
                m.answered += 1
            m.last_answer_sim = sim_now
            m.seen_running = True
            m.waiting_since_wall = None   # it answers: the silence restarts with the next frame

    def check(self, wall_now, sim_now, alive=None):
        """Marks the methods that stopped now; returns [(name, reason)] of those newly stopped.
        alive: {name: bool}, whether a node publishes the method's answers now. A method whose node
        never ran (perception off) is not stopped; one whose node was seen and is gone is."""
        newly = []
        for name, m in self.methods.items():
            if alive is not None and alive.get(name):
                m.seen_running = True
            if m.stopped_at_sim is not None or not m.seen_running:
                continue
            reason = ""
            if alive is not None and alive.get(name) is False:
                reason = "its node is gone (nothing publishes %s)" % m.answer_topic
            elif m.waiting_since_wall is not None and wall_now - m.waiting_since_wall >= self.silence_timeout:
                reason = "no answer on %s for %.0f s of wall time while frames were sent" % (
                    m.answer_topic, wall_now - m.waiting_since_wall)
            if reason:
                m.stopped_at_sim = m.last_answer_sim if m.last_answer_sim is not None else sim_now
                m.stopped_reason = reason
                newly.append((name, reason))
        return newly

    def summary(self):
        return {name: m.summary() for name, m in sorted(self.methods.items())}
