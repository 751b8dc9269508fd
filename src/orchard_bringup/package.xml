<?xml version="1.0"?>
<package format="3">
  <name>orchard_bringup</name>
  <version>0.1.0</version>
  <description>Top-level launch files, the mission executive, configs, per-tree fusion and the report.</description>
  <maintainer email="dev@orchardscout.invalid">OrchardScout developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_msgs</depend>
  <depend>orchard_sim</depend>
  <depend>rospy</depend>
  <depend>actionlib</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <test_depend>rostest</test_depend>
</package>
