<launch>
  <!-- orchard_pcp: the paper's point cloud pipeline (sec. 6) as a nodelet, publishing
       /<ns>/detections (orchard_msgs/TreeDetectionArray, method "pcp"), detections_map, markers
       and ~debug/* clouds on request. Parameters: config/pcp.yaml (+ pcp_fast.yaml, + overlay). -->
  <arg name="manager" default="" doc="nodelet manager to load into; empty: a standalone nodelet process"/>
  <arg name="ns" default="pcp" doc="namespace of the output topics"/>
  <arg name="config" default="$(find orchard_pcp)/config/pcp.yaml" doc="pipeline parameters"/>
  <arg name="fast" default="false" doc="load config/pcp_fast.yaml over config: the fast configuration (same answers)"/>
  <arg name="overlay" default="" doc="YAML file overriding some keys, loaded last"/>
  <arg name="input" default="cloud" doc="cloud: a PointCloud2; depth: a depth image + camera_info"/>
  <arg name="points" default="/camera/depth/color/points"/>
  <arg name="depth" default="/camera/depth/image_rect_raw"/>
  <arg name="camera_info" default="/camera/depth/camera_info"/>
  <arg name="map_frame" default="map"/>
  <arg name="respawn" default="false"/>
  <arg name="queue_size" default="1" doc="input queue: 1 = always the newest frame; more = every frame of a burst answered"/>
  <arg name="trunk_views" default="false" doc="also publish the stems measured alone (trunk diameter, height and width NaN)"/>

  <group ns="$(arg ns)">
    <node pkg="nodelet" type="nodelet" name="pcp" output="screen" respawn="$(arg respawn)"
          args="$(eval ('standalone orchard_pcp/PcpNodelet' if manager == '' else 'load orchard_pcp/PcpNodelet ' + manager))">
      <rosparam command="load" file="$(arg config)"/>
      <rosparam if="$(arg fast)" command="load" file="$(find orchard_pcp)/config/pcp_fast.yaml"/>
      <rosparam if="$(eval overlay != '')" command="load" file="$(arg overlay)"/>
      <param name="input" value="$(arg input)"/>
      <param name="map_frame" value="$(arg map_frame)"/>
      <param name="queue_size" value="$(arg queue_size)"/>
      <param name="publish_trunk_views" value="$(arg trunk_views)"/>
      <remap from="points" to="$(arg points)"/>
      <remap from="depth" to="$(arg depth)"/>
      <remap from="camera_info" to="$(arg camera_info)"/>
    </node>
  </group>
</launch>
