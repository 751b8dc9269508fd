<?xml version="1.0"?>
<package format="3">
  <name>orchard_msgs</name>
  <version>0.1.0</version>
  <description>Messages, services and actions of OrchardScout (trees, detections, OctoMap, drone).</description>
  <maintainer email="dev@orchardscout.invalid">OrchardScout developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>actionlib_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
