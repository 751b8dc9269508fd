<?xml version="1.0"?>
<package format="3">
  <name>orchard_pcp</name>
  <version>0.1.0</version>
  <description>The paper's point cloud pipeline (section 6) for tree detection and height, as a PCL nodelet and a command-line tool.</description>
  <maintainer email="dev@orchardscout.invalid">OrchardScout developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_msgs</depend>
</package>
