<launch>
  <!-- Perception on a recorded bag (DESIGN.md): roslaunch orchard_bringup playback.launch bag:=FILE output:=DIR
       nodes/playback inspects the bag (a missing topic, a truncated or unindexed bag: a clear error, nothing
       written), then starts perception.launch (pcp_input chosen from the bag) and, with a point cloud and tf,
       orchard_mapping's octomap_server.launch + tree_localisation.launch; it plays the bag on sim time, calls
       /tree_fusion/save (OUTPUT/perception.json) and writes the report. The launch ends with it.
       Parameters: config/playback.yaml. -->
  <arg name="bag" doc="rosbag to play"/>
  <arg name="output" doc="folder for playback.json, perception.json and the report"/>
  <arg name="layout" default="auto" doc="auto | mission | realsense"/>
  <arg name="camera" default="camera" doc="realsense-ros namespace of the colour and depth topics"/>
  <arg name="use_tf" default="auto" doc="auto | true | false: false = fixed camera_pitch / camera_height"/>
  <arg name="camera_pitch" default="0.0" doc="deg, + = down: the camera pose without tf"/>
  <arg name="camera_height" default="1.2" doc="m above the ground: the camera pose without tf"/>
  <arg name="gravity" default="auto" doc="auto | imu | pitch: without tf, the camera's pitch and roll from the bag's accelerometer (auto: when it has one), else camera_pitch"/>
  <arg name="pcp_input" default="auto" doc="auto | cloud | depth | aligned"/>
  <arg name="step" default="true" doc="true: deterministic stepping; false: rosbag play -r rate"/>
  <arg name="frames" default="all" doc="all | answered: only the frames the live run answered (a mission bag's recorded detections)"/>
  <arg name="rate" default="0.2" doc="rosbag play rate when step is false"/>
  <arg name="mapping" default="auto" doc="auto | true | false: the mapper (needs a point cloud and tf)"/>
  <arg name="season" default="leafy" doc="leafy | leafless: orchard_pcp's orchard configuration for the trees in the bag"/>
  <arg name="yolo_model" default="" doc="'' = perception.launch's default | yolov3-tiny | yolov3"/>
  <arg name="yolo_weights" default="" doc="'' = orchard_yolo's weights for yolo_model"/>
  <arg name="pcp_overlay" default="" doc="orchard_pcp overlay in place of the season's ('' = the season's; close trunk recordings: $(find orchard_pcp)/config/pcp_trunks.yaml)"/>
  <arg name="pcp_trunk_views" default="false" doc="PCP also publishes stems measured alone (trunk diameter, no height)"/>
  <!-- bag topic names when they differ from realsense-ros' ('' = the realsense-ros name) -->
  <arg name="color_topic" default=""/>
  <arg name="color_info_topic" default=""/>
  <arg name="depth_topic" default=""/>
  <arg name="depth_info_topic" default=""/>
  <arg name="aligned_depth_topic" default=""/>
  <arg name="points_topic" default=""/>
  <arg name="config" default="$(find orchard_bringup)/config/playback.yaml"/>

  <param name="/use_sim_time" value="true"/>
  <node pkg="orchard_bringup" type="playback" name="playback" output="screen" required="true">
    <rosparam command="load" file="$(arg config)"/>
    <param name="bag" value="$(arg bag)"/>
    <param name="output" value="$(arg output)"/>
    <param name="layout" value="$(arg layout)"/>
    <param name="camera" value="$(arg camera)"/>
    <param name="use_tf" value="$(arg use_tf)"/>
    <param name="camera_pitch" value="$(arg camera_pitch)" type="double"/>
    <param name="gravity" value="$(arg gravity)" type="str"/>
    <param name="camera_height" value="$(arg camera_height)" type="double"/>
    <param name="pcp_input" value="$(arg pcp_input)"/>
    <param name="step" value="$(arg step)"/>
    <param name="frames" value="$(arg frames)"/>
    <param name="rate" value="$(arg rate)" type="double"/>
    <param name="mapping" value="$(arg mapping)"/>
    <param name="season" value="$(arg season)" type="str"/>
    <param name="yolo_model" value="$(arg yolo_model)" type="str"/>
    <param name="yolo_weights" value="$(arg yolo_weights)" type="str"/>
    <param name="pcp_overlay" value="$(arg pcp_overlay)" type="str"/>
    <param name="pcp_trunk_views" value="$(arg pcp_trunk_views)"/>
    <param name="topics/color" value="$(arg color_topic)" type="str"/>
    <param name="topics/color_info" value="$(arg color_info_topic)" type="str"/>
    <param name="topics/depth" value="$(arg depth_topic)" type="str"/>
    <param name="topics/depth_info" value="$(arg depth_info_topic)" type="str"/>
    <param name="topics/aligned_depth" value="$(arg aligned_depth_topic)" type="str"/>
    <param name="topics/points" value="$(arg points_topic)" type="str"/>
  </node>
</launch>
