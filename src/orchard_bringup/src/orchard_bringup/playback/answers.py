"""Which frame each detector owes an answer to, and the answers themselves (a FrameLog).

Stepping gives a detector its next frame only once it answered the last one (stepping.py). The
subscribers' threads report answers here; the playback thread waits. A detector that misses
``max_missed_answers`` frames in a row is no longer waited for, so that one dead detector cannot
hold the playback for answer_timeout at every frame. ROS-free.
"""
import threading
import time

from .frame_log import FrameLog
from .layout import MAPPER, PCP


class AnswerTracker:
    def __init__(self, answer_timeout, max_missed_answers, log, is_shutdown=lambda: False):
        self.answer_timeout = answer_timeout
        self.max_missed_answers = max_missed_answers
        self.log = log                   # log(level, text)
        self.is_shutdown = is_shutdown
        self.frame_log = FrameLog()
        self.cond = threading.Condition()
        self.pending = {}                # detector -> stamp (float) awaited
        self.answered = set()
        self.pcp_dropped = None          # PCP's dropped-frames counter, once heard
        self.disabled = set()            # detectors that stopped answering
        self.misses_in_a_row = {}

    # -- the subscribers' side -------------------------------------------------------------------
    def detections(self, method, stamp, records):
        """A detector's answer: its detection records of the frame at ``stamp``."""
        with self.cond:
            self.frame_log.add(method, stamp, records)
            self._answer(method, stamp)

    def dropped(self, count):
        """PCP's dropped-frames counter: a rise while a frame is pending is PCP's answer (a miss)."""
        with self.cond:
            if self.pcp_dropped is not None and count > self.pcp_dropped and PCP in self.pending:
                self.frame_log.miss(PCP, self.pending[PCP])
                self.answered.add(PCP)
                self.cond.notify_all()
            self.pcp_dropped = count
            self.cond.notify_all()

    def map_updated(self, stamp):
        """The mapper published the map of the cloud at ``stamp``."""
        with self.cond:
            self._answer(MAPPER, stamp)

    def _answer(self, detector, stamp):
        if detector in self.pending and abs(self.pending[detector] - stamp) < 1e-6:
            self.answered.add(detector)
            self.cond.notify_all()

    # -- the playback's side ---------------------------------------------------------------------
    def expect(self, detector, stamp):
        """The frame at ``stamp`` goes to ``detector`` now."""
        with self.cond:
            self.pending[detector] = stamp
            self.answered.discard(detector)

    def wait(self, detector):
        """Until ``detector`` answered its pending frame, answer_timeout (a miss) or shutdown."""
        deadline = time.time() + self.answer_timeout
        with self.cond:
            stamp = self.pending.get(detector)
            if stamp is None:
                return  # its frame was not sent (a compressed image that did not decode): nothing is owed
            while detector not in self.answered and detector not in self.disabled and time.time() < deadline \
                    and not self.is_shutdown():
                self.cond.wait(0.1)
            ok = detector in self.answered or detector in self.disabled
            self.pending.pop(detector, None)
            self.answered.discard(detector)
        if ok:
            self.misses_in_a_row[detector] = 0
            return
        self._missed(detector, stamp)

    def _missed(self, detector, stamp):
        self.frame_log.miss(detector, stamp)
        n = self.misses_in_a_row[detector] = self.misses_in_a_row.get(detector, 0) + 1
        self.log("warn", "%s gave no answer to the frame at %.3f s within %.0f s (answer_timeout)"
                 % (detector, stamp, self.answer_timeout))
        if n >= self.max_missed_answers:
            self.disabled.add(detector)
            self.log("error", "%s missed %d frames in a row: no longer waiting for it (its detections, if any, "
                     "are not deterministic)" % (detector, n))
