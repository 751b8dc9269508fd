<launch>
  <!-- planner_node alone: /plan_path on the OctoMap from /octomap_binary (or map_file). -->
  <arg name="config" default="$(find orchard_planner)/config/planner.yaml" doc="planner parameters (YAML)"/>
  <arg name="overlay" default="" doc="optional YAML loaded after config, overriding it"/>
  <arg name="map_file" default="" doc=".bt / .ot map loaded at start; empty: wait for octomap_binary"/>
  <arg name="map_topic" default="/octomap_binary" doc="orchard_msgs/Octomap input"/>
  <arg name="respawn" default="false"/>
  <arg name="output" default="screen"/>
  <node pkg="orchard_planner" type="planner_node" name="planner_node" output="$(arg output)" respawn="$(arg respawn)">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(eval overlay != '')" command="load" file="$(arg overlay)"/>
    <param name="map_file" value="$(arg map_file)"/>
    <remap from="octomap_binary" to="$(arg map_topic)"/>
  </node>
</launch>
