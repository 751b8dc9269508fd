"""The playback's log: rospy's once the node is initialised, stderr before (``--inspect``, a
refused bag without a master)."""
import sys

import rospy


def log(level, text):
    if rospy.core.is_initialized():
        {"info": rospy.loginfo, "warn": rospy.logwarn, "error": rospy.logerr}[level]("[playback] " + text)
    else:
        print("[playback] %s: %s" % (level.upper(), text), file=sys.stderr)
