"""Rate mode (``step false``): ``rosbag play`` at a fixed rate, not deterministic (ROS-free parts)."""
import time

QUIET_S = 3.0     # s wall without a new answer: the detectors are done with the last frames
POLL_S = 0.5


def rosbag_play_command(plan, rate, bag_path):
    """``rosbag play`` of the plan's topics on the clock; renamed topics remapped, compressed ones
    left to the node's decoding relay."""
    decoders = plan.decode()
    remaps = ["%s:=%s" % (t, o) for t, o in sorted(plan.redirects.items()) if t not in decoders]
    return ["rosbag", "play", "--clock", "-q", "-r", str(rate), bag_path] + remaps + ["--topics"] + plan.play_topics


def wait_until_quiet(counts, is_shutdown, quiet_s=QUIET_S, poll_s=POLL_S, sleep=time.sleep):
    """Returns once ``counts()`` did not change for ``quiet_s`` (or at shutdown)."""
    quiet, last = 0.0, None
    while quiet < quiet_s and not is_shutdown():
        now = counts()
        quiet = quiet + poll_s if now == last else 0.0
        last = now
        sleep(poll_s)
