<?xml version="1.0"?>
<!-- YOLOv3 / YOLOv3-tiny tree detection on the camera stream (orchard_yolo README, node yolo_detector).
     roslaunch orchard_yolo yolo_detector.launch [model:=yolov3-tiny|yolov3] [weights:=FILE] [runtime:=auto] -->
<launch>
  <arg name="model" default="yolov3-tiny"/>
  <arg name="weights" default=""/>                 <!-- "" = weights/<model>_orchard.pt of this package -->
  <arg name="runtime" default="auto"/>      <!-- auto | onnxruntime | onnxruntime-int8 | torch -->
  <arg name="config" default="$(find orchard_yolo)/config/yolo_detector.yaml"/>
  <arg name="camera" default="camera"/>            <!-- realsense-ros namespace of the colour / depth topics -->
  <arg name="trees" default="/trees/map"/>
  <arg name="use_depth" default="true"/>
  <arg name="respawn" default="false"/>
  <arg name="output" default="screen"/>
  <arg name="gate_topic" default=""/>
  <arg name="image_queue" default="3"/>            <!-- colour images queued while the detector works -->              <!-- orchard_msgs/RecordingGate: skip the frames it closes; "" = every frame -->

  <node pkg="orchard_yolo" type="yolo_detector" name="yolo_detector" output="$(arg output)" respawn="$(arg respawn)">
    <rosparam command="load" file="$(arg config)"/>
    <param name="model" value="$(arg model)"/>
    <param name="weights" value="$(arg weights)"/>
    <param name="runtime" value="$(arg runtime)"/>
    <param name="use_depth" value="$(arg use_depth)"/>
    <param name="gate_topic" value="$(arg gate_topic)"/>
    <param name="image_queue" value="$(arg image_queue)"/>
    <remap from="camera/color/image_raw" to="$(arg camera)/color/image_raw"/>
    <remap from="camera/color/camera_info" to="$(arg camera)/color/camera_info"/>
    <remap from="camera/aligned_depth_to_color/image_raw" to="$(arg camera)/aligned_depth_to_color/image_raw"/>
    <remap from="trees/map" to="$(arg trees)"/>
  </node>
</launch>
