"""Error logs of a sensor-rate node, at most one per problem and period, and callbacks that log
instead of dying on a malformed message (ROS-free: the sink is the node's logger)."""
import math
import time


class ThrottledLog:
    def __init__(self, period, sink, prefix="", clock=time.monotonic):
        self.period, self.sink, self.prefix, self.clock = period, sink, prefix, clock
        self.last = {}     # problem key -> time of its last line

    def __call__(self, key, text, *args):
        """sink(prefix + text, *args) unless ``key`` was logged within the period."""
        now = self.clock()
        if now - self.last.get(key, -math.inf) >= self.period:
            self.last[key] = now
            self.sink(self.prefix + text, *args)


def guarded(name, fn, log):
    """fn(msg) that logs ``log(name, ...)`` instead of raising."""
    def callback(msg):
        try:
            fn(msg)
        except Exception as e:    # noqa: BLE001 -- the node must outlive any one message
            log(name, "%s: message dropped: %s: %s", name, type(e).__name__, e)
    return callback
