<?xml version="1.0"?>
<package format="3">
  <name>orchard_mapping</name>
  <version>0.1.0</version>
  <description>Scouting waypoints (paper eq. 1), OctoMap mapping nodelet, tree and row localisation, data-collection waypoints.</description>
  <maintainer email="dev@orchardscout.invalid">OrchardScout developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_msgs</depend>
</package>
