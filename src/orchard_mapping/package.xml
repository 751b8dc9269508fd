<?xml version="1.0"?>
<package format="3">
  <name>orchard_mapping</name>
  <version>0.1.0</version>
  <description>Scouting waypoints (paper eq. 1), an OctoMap mapping nodelet in the style of
    octomap_server with fast scan insertion, tree and row localisation, data-collection waypoints
    (paper sections 4.1-4.3).</description>
  <maintainer email="dev@orchardscout.invalid">OrchardScout developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>nodelet</depend>
  <depend>orchard_msgs</depend>
  <depend>orchard_plumbing</depend>
  <depend>pluginlib</depend>
  <depend>roscpp</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>visualization_msgs</depend>
  <depend>octomap</depend>

  <!-- The Python evaluation of localisation (orchard_mapping.evaluation, plot). -->
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>rospy</test_depend>
  <test_depend>roslaunch</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
