"""The mission's recording gate as a step function of time (ROS-free).

The mission publishes each switch of a data-collection hover stamped with its time
(orchard_msgs/RecordingGate on /mission/recording); a frame counts when the gate was open at the
frame's stamp. tree_fusion counts views by it; yolo_detector skips the frames it closes.
"""
import bisect


class GateTimeline:
    """(stamp, open) switches in time order; ``open_at(t)`` is the state at time t."""

    KEEP = 10000          # switches kept (a long mission has a few hundred)

    def __init__(self, enabled=True):
        self.enabled = enabled
        self.stamps, self.values = [], []

    def set(self, stamp, value):
        k = bisect.bisect_right(self.stamps, stamp)
        self.stamps.insert(k, stamp)
        self.values.insert(k, bool(value))
        if len(self.stamps) > self.KEEP:
            del self.stamps[:self.KEEP // 2], self.values[:self.KEEP // 2]

    def open_at(self, stamp):
        """Open at ``stamp`` (always, when the timeline is not enabled)."""
        if not self.enabled:
            return True
        k = bisect.bisect_right(self.stamps, stamp)
        return k > 0 and self.values[k - 1]

    @property
    def known(self):
        """Whether any switch has been heard of."""
        return bool(self.stamps)

    def decided_at(self, stamp):
        """Whether the state at ``stamp`` is final: a switch at or after it has arrived (switches
        come from one publisher, in order, so none earlier can still be on its way)."""
        return bool(self.stamps) and self.stamps[-1] >= stamp
