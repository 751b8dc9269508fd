<?xml version="1.0"?>
<package format="3">
  <name>orchard_plumbing</name>
  <version>0.1.0</version>
  <description>The workspace's one vocabulary: the pinhole camera (image_geometry), transforms (tf2 /
    tf_conversions), depth to points, PointCloud2 validation, OctoMap stream and file checks, table-driven parameter readers for C++
    and Python, and the atomic file writer. ROS-free cores (a Python module, header-only C++) that
    every package uses.</description>
  <maintainer email="dev@orchardscout.invalid">OrchardScout developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_msgs</depend>
  <depend>roscpp</depend>
  <depend>rospy</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>image_geometry</depend>
  <depend>tf2</depend>
  <depend>tf_conversions</depend>
  <depend>octomap</depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>gtest</test_depend>
</package>
