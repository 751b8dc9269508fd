<?xml version="1.0"?>
<package format="3">
  <name>orchard_planner</name>
  <version>0.1.0</version>
  <description>OMPL 3D path planning against the OctoMap (replaces the paper's MoveIt, section 4.4): a
    ROS-free planner core (distance-map collision checks for a spherical drone, RRTConnect, RRT*,
    Informed RRT*, BIT*), tour ordering of the data-collection waypoints, and planner_node serving
    /plan_path.</description>
  <maintainer email="dev@orchardscout.invalid">OrchardScout developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>orchard_msgs</depend>
  <depend>orchard_plumbing</depend>
  <depend>roscpp</depend>
  <depend>tf2</depend>
  <depend>octomap</depend>
  <depend>ompl</depend>

  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>roslaunch</test_depend>
  <test_depend>rospy</test_depend>
</package>
