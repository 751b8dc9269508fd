<?xml version="1.0"?>
<package format="3">
  <name>orchard_bringup</name>
  <version>0.1.0</version>
  <description>Top-level launch files, the mission executive, configs, per-tree fusion and the report.</description>
  <maintainer email="dev@orchardscout.invalid">OrchardScout developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_msgs</depend>
  <depend>orchard_plumbing</depend>
  <depend>rospy</depend>
  <depend>actionlib</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <exec_depend>orchard_mapping</exec_depend>
  <exec_depend>orchard_planner</exec_depend>
  <exec_depend>orchard_sim</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>orchard_pcp</exec_depend>
  <exec_depend>orchard_yolo</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rosservice</exec_depend>
  <exec_depend>rospkg</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
</package>
