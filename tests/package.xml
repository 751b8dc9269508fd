<?xml version="1.0"?>
<package format="3">
  <name>orchard_integration_tests</name>
  <version>0.1.0</version>
  <description>Workspace-level integration tests (rostest) across OrchardScout packages.</description>
  <maintainer email="dev@orchardscout.invalid">OrchardScout developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <test_depend>rostest</test_depend>
  <test_depend>orchard_sim</test_depend>
  <test_depend>orchard_bringup</test_depend>
</package>
