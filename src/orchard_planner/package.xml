<?xml version="1.0"?>
<package format="3">
  <name>orchard_planner</name>
  <version>0.1.0</version>
  <description>OMPL 3D path planning against the OctoMap (replaces the paper's MoveIt, section 4.4).</description>
  <maintainer email="dev@orchardscout.invalid">OrchardScout developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_msgs</depend>
</package>
