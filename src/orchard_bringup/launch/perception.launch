<launch>
  <!-- Perception on the camera topics, live (mission.launch) or from a bag (playback.launch):
       the paper's point cloud pipeline (orchard_pcp, fast configuration: the same answers) and
       YOLOv3-tiny or YOLOv3 on RGB (orchard_yolo). Topics follow realsense-ros (DESIGN.md). -->
  <arg name="camera" default="camera" doc="realsense-ros namespace of the colour and depth topics"/>
  <arg name="pcp_input" default="cloud" doc="cloud: /camera/depth/color/points; depth: depth image + camera_info"/>
  <arg name="pcp_fast" default="true" doc="orchard_pcp's fast configuration (same detections as the paper's order)"/>
  <arg name="pcp_overlay" default="" doc="YAML overriding some orchard_pcp parameters"/>
  <arg name="yolo_model" default="yolov3-tiny" doc="yolov3-tiny | yolov3"/>
  <arg name="yolo_weights" default="" doc="empty: the package's trained weights for yolo_model"/>
  <arg name="yolo_runtime" default="onnxruntime" doc="onnxruntime | onnxruntime-int8 | torch"/>
  <arg name="trees" default="/trees/map" doc="mapped trees the detections are matched to"/>
  <arg name="map_frame" default="map"/>

  <include file="$(find orchard_pcp)/launch/pcp.launch">
    <arg name="input" value="$(arg pcp_input)"/>
    <arg name="fast" value="$(arg pcp_fast)"/>
    <arg name="overlay" value="$(arg pcp_overlay)"/>
    <arg name="points" value="/$(arg camera)/depth/color/points"/>
    <arg name="depth" value="/$(arg camera)/depth/image_rect_raw"/>
    <arg name="camera_info" value="/$(arg camera)/depth/camera_info"/>
    <arg name="map_frame" value="$(arg map_frame)"/>
  </include>
  <include file="$(find orchard_yolo)/launch/yolo_detector.launch">
    <arg name="model" value="$(arg yolo_model)"/>
    <arg name="weights" value="$(arg yolo_weights)"/>
    <arg name="runtime" value="$(arg yolo_runtime)"/>
    <arg name="camera" value="$(arg camera)"/>
    <arg name="trees" value="$(arg trees)"/>
  </include>
</launch>
