<launch>
  <!-- Perception on the camera topics, live (mission.launch) or from a bag (playback.launch):
       the paper's point cloud pipeline (orchard_pcp, fast configuration: the same answers),
       YOLOv3-tiny or YOLOv3 on RGB (orchard_yolo), and tree_fusion (per-tree fusion of both, the
       fused detector, the section 8 evaluation; /tree_fusion/save writes OUTPUT/perception.json).
       Topics follow realsense-ros (DESIGN.md). -->
  <arg name="camera" default="camera" doc="realsense-ros namespace of the colour and depth topics"/>
  <arg name="pcp_input" default="cloud" doc="cloud: /camera/depth/color/points; depth: the depth image + its camera_info; aligned: the depth aligned to colour + the colour camera_info (realsense-ros aligned-depth recordings)"/>
  <arg name="pcp_depth" default="$(eval '/' + arg('camera') + ('/aligned_depth_to_color/image_raw' if arg('pcp_input') == 'aligned' else '/depth/image_rect_raw'))"
       doc="PCP's depth image (pcp_input depth or aligned)"/>
  <arg name="pcp_depth_info" default="$(eval '/' + arg('camera') + ('/color/camera_info' if arg('pcp_input') == 'aligned' else '/depth/camera_info'))"
       doc="the camera_info of that depth image"/>
  <arg name="pcp_fast" default="true" doc="orchard_pcp's fast configuration (same detections as the paper's order)"/>
  <arg name="season" default="leafy" doc="leafy | leafless: picks orchard_pcp's orchard configuration (config/pcp_SEASON.yaml)"/>
  <arg name="pcp_overlay" default="$(find orchard_pcp)/config/pcp_$(arg season).yaml"
       doc="YAML overriding some orchard_pcp parameters (default: the season's orchard configuration; empty: the paper's)"/>
  <arg name="pcp_trunk_views" default="false" doc="PCP also publishes the stems it measures alone (trunk diameter, height NaN)"/>
  <arg name="yolo_model" default="yolov3-tiny" doc="yolov3-tiny | yolov3"/>
  <arg name="yolo_weights" default="" doc="empty: the package's trained weights for yolo_model"/>
  <arg name="yolo_runtime" default="auto" doc="auto (int8 where this CPU computes it exactly and fast: VNNI / AMX / ARM dot product; else fp32, named in the log) | onnxruntime | onnxruntime-int8 | torch"/>
  <arg name="trees" default="/trees/map" doc="mapped trees the detections are matched to"/>
  <arg name="map_frame" default="map"/>
  <arg name="fusion" default="true" doc="run tree_fusion"/>
  <arg name="output" default="" doc="folder of perception.json and frames/ (empty: /tree_fusion/save refuses)"/>
  <arg name="source" default="live" doc="live | bag, written into perception.json"/>
  <arg name="yolo_gate" default="true" doc="live: YOLO skips the frames the recording gate closes (saves its CPU outside the hovers)"/>
  <arg name="gate" default="$(eval arg('source') == 'live')" doc="only frames while /mission/recording is true count (default: true live, false for bags)"/>
  <arg name="fusion_config" default="$(find orchard_bringup)/config/fusion.yaml" doc="tree_fusion parameters"/>

  <include file="$(find orchard_pcp)/launch/pcp.launch">
    <arg name="input" value="$(eval 'depth' if arg('pcp_input') == 'aligned' else arg('pcp_input'))"/>
    <arg name="fast" value="$(arg pcp_fast)"/>
    <arg name="overlay" value="$(arg pcp_overlay)"/>
    <arg name="trunk_views" value="$(arg pcp_trunk_views)"/>
    <arg name="points" value="/$(arg camera)/depth/color/points"/>
    <arg name="depth" value="$(arg pcp_depth)"/>
    <arg name="camera_info" value="$(arg pcp_depth_info)"/>
    <arg name="map_frame" value="$(arg map_frame)"/>
    <!-- every recorded frame answered, live as on playback, when the CPU is busy -->
    <arg name="queue_size" value="3"/>
  </include>
  <include file="$(find orchard_yolo)/launch/yolo_detector.launch">
    <arg name="model" value="$(arg yolo_model)"/>
    <arg name="weights" value="$(arg yolo_weights)"/>
    <arg name="runtime" value="$(arg yolo_runtime)"/>
    <arg name="camera" value="$(arg camera)"/>
    <arg name="trees" value="$(arg trees)"/>
    <!-- yolo_gate (default true): live, YOLO spends no CPU on frames the recording gate closes (no
         one counts them); it then meets a hover's first frames at once, often before their tf, and
         waits for it (yolo_detector's tf_timeout) -->
    <arg name="gate_topic" value="$(eval '/mission/recording' if arg('yolo_gate') and arg('gate') and arg('source') == 'live' else '')"/>
  </include>
  <node if="$(arg fusion)" pkg="orchard_bringup" type="tree_fusion" name="tree_fusion" output="screen">
    <rosparam command="load" file="$(arg fusion_config)"/>
    <param name="map_frame" value="$(arg map_frame)"/>
    <param name="node/output" value="$(arg output)"/>
    <param name="node/use_gate" value="$(arg gate)"/>
    <param name="node/source" value="$(arg source)"/>
    <remap from="trees/map" to="$(arg trees)"/>
    <remap from="camera/color/image_raw" to="/$(arg camera)/color/image_raw"/>
    <remap from="camera/color/camera_info" to="/$(arg camera)/color/camera_info"/>
  </node>
</launch>
