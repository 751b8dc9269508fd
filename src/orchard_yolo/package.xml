<?xml version="1.0"?>
<package format="3">
  <name>orchard_yolo</name>
  <version>0.1.0</version>
  <description>YOLOv3 and YOLOv3-tiny tree detection (paper sections 7-8) in PyTorch: networks built from
    Darknet cfg files, Darknet .weights I/O, training, evaluation in the paper's table 1 layout, ONNX
    Runtime inference, and the yolo_detector node with per-tree height estimates.</description>
  <maintainer email="dev@orchardscout.invalid">OrchardScout developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>orchard_msgs</depend>
  <depend>orchard_plumbing</depend>
  <depend>rospy</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>tf2_ros</depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- torch==2.13.0 (CPU), onnx, onnxruntime: pinned in the workspace's requirements.txt (venv) -->
  <test_depend>roslaunch</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
</package>
