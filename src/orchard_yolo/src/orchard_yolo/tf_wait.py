"""Waiting for an image's transform: until tf has caught up with the image, not a fixed time.

An image and its pose travel on different connections; on a busy machine the image can come
first, by more than any fixed short wait. Waiting until the transform at the image's stamp exists,
or tf has moved past that stamp without it (a real gap: waiting longer will not help), costs nothing
when tf is on time and gives the same answer as a replay where it always is. Wall time, since ROS
time stands still while a stepped bag waits for this very answer.
"""
import time

import rospy
import tf2_ros

TF_ERRORS = (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException)


def wait_wall(ready, timeout, step=0.002):
    """Polls ready() until it holds or ``timeout`` s of wall time pass; returns ready()'s last value."""
    deadline = time.monotonic() + timeout
    while True:
        ok = ready()
        if ok or time.monotonic() >= deadline:
            return ok
        time.sleep(step)


def tf_caught_up(buffer, target, source, stamp):
    """Whether waiting longer cannot change the lookup of ``target <- source`` at ``stamp``: the
    transform is there, or the chain's latest common time is already past ``stamp``."""
    if buffer.can_transform(target, source, stamp):
        return True
    try:
        latest = buffer.lookup_transform(target, source, rospy.Time(0)).header.stamp
    except TF_ERRORS:
        return False
    return latest > stamp


def wait_for_transform(buffer, target, source, stamp, timeout):
    """Waits (wall time, at most ``timeout`` s) until tf_caught_up; True when the transform at
    ``stamp`` can then be looked up."""
    wait_wall(lambda: tf_caught_up(buffer, target, source, stamp), timeout)
    return buffer.can_transform(target, source, stamp)
