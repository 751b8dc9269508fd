"""The client of the drone's action and services: fly_to goals one by one (actionlib), the odometry
bookkeeping (home, flown distance, a decimated trail), the simulator's collision count, take-off,
landing and the camera switch. The names are relative (names.py): the simulator and a real drone's
driver offer the same action and services.
"""
import math
import threading
import time

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from orchard_msgs.msg import CollisionEvent, FlyToAction, FlyToGoal
from std_srvs.srv import SetBool, Trigger

from orchard_plumbing import messages

from . import names


class Flight:
    """fly_to goals one at a time, with the odometry and collisions they cause.

    A plain ActionClient with one goal handle per goal: SimpleActionClient logs an error for every
    late status of the previous goal when goals follow each other this quickly.
    """

    def __init__(self, tolerance=0.1, goal_timeout=120.0, trail_step=0.2, name="[flight]"):
        self.tolerance = float(tolerance)
        self.goal_timeout = float(goal_timeout)
        self.trail_step = float(trail_step)
        self.name = name
        self.client = actionlib.ActionClient(names.FLY_TO, FlyToAction)
        self.lock = threading.Lock()
        self.odom = None
        self.odom_yaw = 0.0
        self.home = None
        self.flown = 0.0
        self.collisions = 0
        self.failed_goals = []
        self.trail = []          # (x, y, z) every trail_step m of flight, for plots
        rospy.Subscriber(names.ODOM, Odometry, self._odom, queue_size=50)
        rospy.Subscriber(names.COLLISIONS, CollisionEvent, self._collision, queue_size=10)

    def _odom(self, msg):
        p = msg.pose.pose.position
        with self.lock:
            if self.home is None:
                self.home = (p.x, p.y, p.z)
            if self.odom is not None:
                self.flown += math.sqrt((p.x - self.odom[0]) ** 2 + (p.y - self.odom[1]) ** 2
                                        + (p.z - self.odom[2]) ** 2)
            self.odom = (p.x, p.y, p.z)
            self.odom_yaw = messages.yaw_of(msg.pose.pose.orientation)
            if not self.trail or math.dist(self.trail[-1], self.odom) >= self.trail_step:
                self.trail.append(self.odom)

    def _collision(self, msg):
        self.collisions = max(self.collisions, msg.count)

    def wait_for_server(self, timeout):
        return self.client.wait_for_server(rospy.Duration(timeout))

    def fly(self, x, y, z, yaw, pitch, speed, tolerance=None):
        """Flies to (x, y, z, yaw) with the gimbal at pitch (rad, NaN keeps it). Returns (ok, message)."""
        goal = FlyToGoal()
        goal.target = PoseStamped()
        goal.target.header.frame_id = "map"
        goal.target.pose.position.x, goal.target.pose.position.y, goal.target.pose.position.z = x, y, z
        goal.target.pose.orientation.z = math.sin(0.5 * yaw)
        goal.target.pose.orientation.w = math.cos(0.5 * yaw)
        goal.speed = speed
        goal.tolerance = self.tolerance if tolerance is None else float(tolerance)
        goal.gimbal_pitch = pitch
        handle = self.client.send_goal(goal)
        deadline = time.time() + self.goal_timeout
        while (not rospy.is_shutdown() and time.time() < deadline
               and handle.get_comm_state() != actionlib.CommState.DONE):
            time.sleep(0.005)
        done = handle.get_comm_state() == actionlib.CommState.DONE
        state = handle.get_terminal_state() if done else GoalStatus.ACTIVE
        result = handle.get_result() if done else None
        if state != GoalStatus.SUCCEEDED:
            if result:
                message = result.message
            elif rospy.is_shutdown():
                message = "shut down"
            elif not done:
                message = "timed out after %.0f s" % self.goal_timeout
            else:
                message = "no result (state %d)" % state
            self.failed_goals.append("(%.2f, %.2f, %.2f): %s" % (x, y, z, message))
            rospy.logwarn("%s fly_to (%.2f, %.2f, %.2f) failed: %s", self.name, x, y, z, message)
            if not done:
                handle.cancel()
            return False, message
        return True, ""

    def fly_poses(self, poses, pitch, speed, label):
        started = rospy.get_time()
        ok = 0
        for i, pose in enumerate(poses):
            if rospy.is_shutdown():
                break
            ok += self.fly(pose.position.x, pose.position.y, pose.position.z, messages.yaw_of(pose.orientation), pitch,
                           speed)[0]
            if (i + 1) % 25 == 0:
                rospy.loginfo("%s %s: %d / %d waypoints, sim time %.0f s", self.name, label, i + 1, len(poses),
                              rospy.get_time() - started)
        return ok


def take_off():
    """(success, message) of the drone's take-off service."""
    res = rospy.ServiceProxy(names.TAKEOFF, Trigger)()
    return res.success, res.message


def land():
    """(success, message) of the drone's landing service."""
    res = rospy.ServiceProxy(names.LAND, Trigger)()
    return res.success, res.message


def enable_camera(on):
    """Switches the camera's streams on or off."""
    rospy.ServiceProxy(names.CAMERA_ENABLE, SetBool)(bool(on))
