<?xml version="1.0"?>
<package format="3">
  <name>orchard_yolo</name>
  <version>0.1.0</version>
  <description>YOLOv3 and YOLOv3-tiny tree detection (paper section 7) in PyTorch.</description>
  <maintainer email="dev@orchardscout.invalid">OrchardScout developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_msgs</depend>
</package>
