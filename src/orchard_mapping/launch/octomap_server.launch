<launch>
  <!-- OctoMap mapping in the style of octomap_server (paper sec. 4.2): the nodelet
       orchard_mapping/OctomapServerNodelet, standalone or in a given manager. -->
  <arg name="manager" default="" doc="nodelet manager to load into; empty = standalone"/>
  <arg name="name" default="octomap_server"/>
  <arg name="cloud_topic" default="/camera/depth/color/points" doc="PointCloud2 to map"/>
  <arg name="config" default="$(find orchard_mapping)/config/octomap_server.yaml"/>
  <arg name="overlay" default="" doc="optional YAML loaded after config (overrides)"/>
  <arg name="resolution" default="0.05" doc="m"/>
  <arg name="map_file" default="" doc=".bt / .ot map to start from"/>
  <arg name="respawn" default="false"/>

  <arg name="command" value="standalone orchard_mapping/OctomapServerNodelet" if="$(eval manager == '')"/>
  <arg name="command" value="load orchard_mapping/OctomapServerNodelet $(arg manager)" unless="$(eval manager == '')"/>
  <node pkg="nodelet" type="nodelet" name="$(arg name)" args="$(arg command)" output="screen"
        respawn="$(arg respawn)">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam command="load" file="$(arg overlay)" if="$(eval overlay != '')"/>
    <param name="resolution" value="$(arg resolution)"/>
    <param name="map_file" value="$(arg map_file)"/>
    <remap from="cloud_in" to="$(arg cloud_topic)"/>
  </node>
</launch>
