<?xml version="1.0"?>
<package format="3">
  <name>orchard_pcp</name>
  <version>0.1.0</version>
  <description>The paper's point cloud pipeline (section 6) for tree detection and height, as a PCL nodelet and a command-line tool.</description>
  <maintainer email="dev@orchardscout.invalid">OrchardScout developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>std_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>orchard_msgs</depend>
  <depend>orchard_plumbing</depend>
  <depend>image_geometry</depend>
  <depend>libpcl-all-dev</depend>
  <depend>eigen</depend>
  <!-- libyaml (C, Debian libyaml-dev, in scripts/debian-packages.txt) reads config/pcp.yaml in the core. -->
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>orchard_sim</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
