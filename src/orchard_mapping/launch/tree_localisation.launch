<launch>
  <!-- Tree and row localisation from the map's occupied voxel centres (paper sec. 4.3). -->
  <arg name="config" default="$(find orchard_mapping)/config/tree_localisation.yaml"/>
  <arg name="overlay" default="" doc="optional YAML loaded after config (overrides)"/>
  <arg name="resolution" default="0.05" doc="m, the map's voxel size"/>
  <arg name="centers_topic" default="/octomap_point_cloud_centers"/>
  <node pkg="orchard_mapping" type="tree_localisation_node" name="tree_localisation" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam command="load" file="$(arg overlay)" if="$(eval overlay != '')"/>
    <param name="resolution" value="$(arg resolution)"/>
    <remap from="octomap_point_cloud_centers" to="$(arg centers_topic)"/>
  </node>
</launch>
