<launch>
  <!-- Scout and map (paper sec. 4.1-4.3) in the simulator: fly the scouting waypoints with
       drone/fly_to, map with the OctoMap nodelet, localise trees and rows, (lane pass, localise
       again), save the map and write OUTPUT/trees.csv, localisation.json and top_view.png. -->
  <!-- World args: the same on every launch file that starts the simulator (DESIGN.md). -->
  <arg name="rows" default="3"/>
  <arg name="trees_per_row" default="5"/>
  <arg name="row_spacing" default="4.0" doc="m"/>
  <arg name="tree_spacing" default="1.5" doc="m"/>
  <arg name="row_angle" default="0.0" doc="deg between the rows and the map x axis"/>
  <arg name="missing" default="0"/>
  <arg name="height_min" default="1.5" doc="m"/>
  <arg name="height_max" default="3.0" doc="m (h_tree_max of eq. 1)"/>
  <arg name="seed" default="0"/>
  <arg name="season" default="leafy"/>
  <arg name="day" default="0"/>
  <arg name="ground_clutter" default="0.0" doc="0..1: a drip line, clods and grass tufts along the rows (real ground)"/>
  <arg name="output" default="$(env HOME)/.ros/orchard_mapping" doc="folder for the map, trees.csv, localisation.json, top_view.png"/>
  <!-- Simulator. -->
  <arg name="real_time_factor" default="0" doc="0 = as fast as possible"/>
  <arg name="camera_enabled" default="true"/>
  <arg name="depth_width" default="1280"/>
  <arg name="depth_height" default="720"/>
  <arg name="color_width" default="1280"/>
  <arg name="color_height" default="720"/>
  <arg name="fps" default="6" doc="Hz, both streams: 6 is the D435i's 1280x720 mode that keeps scouting at or above real time on 2 cores (15 and 30 are its others)"/>
  <arg name="camera_config" default="$(find orchard_sim)/config/camera.yaml" doc="the simulated D435i's YAML"/>
  <!-- Mapping and mission. -->
  <arg name="resolution" default="0.05" doc="m, voxel size"/>
  <arg name="fov_horizontal" default="0" doc="deg, FoV_h of eq. 1; 0 = from /camera/depth/camera_info"/>
  <arg name="margin" default="0.0" doc="m, border flown around the field"/>
  <arg name="lane_pass" default="true" doc="fly the lanes after scouting to map the trunks"/>
  <arg name="required" default="true" doc="end the launch when the mission ends"/>
  <arg name="mission_overlay" default="" doc="optional YAML over config/scout_and_map.yaml"/>

  <include file="$(find orchard_sim)/launch/sim.launch">
    <arg name="rows" value="$(arg rows)"/>
    <arg name="trees_per_row" value="$(arg trees_per_row)"/>
    <arg name="row_spacing" value="$(arg row_spacing)"/>
    <arg name="tree_spacing" value="$(arg tree_spacing)"/>
    <arg name="row_angle" value="$(arg row_angle)"/>
    <arg name="missing" value="$(arg missing)"/>
    <arg name="height_min" value="$(arg height_min)"/>
    <arg name="height_max" value="$(arg height_max)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="season" value="$(arg season)"/>
    <arg name="day" value="$(arg day)"/>
    <arg name="ground_clutter" value="$(arg ground_clutter)"/>
    <arg name="output" value="$(arg output)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="camera_enabled" value="$(arg camera_enabled)"/>
    <arg name="depth_width" value="$(arg depth_width)"/>
    <arg name="depth_height" value="$(arg depth_height)"/>
    <arg name="color_width" value="$(arg color_width)"/>
    <arg name="color_height" value="$(arg color_height)"/>
    <arg name="fps" value="$(arg fps)"/>
    <arg name="camera_config" value="$(arg camera_config)"/>
  </include>

  <include file="$(find orchard_mapping)/launch/octomap_server.launch">
    <arg name="resolution" value="$(arg resolution)"/>
  </include>
  <include file="$(find orchard_mapping)/launch/tree_localisation.launch">
    <arg name="resolution" value="$(arg resolution)"/>
  </include>

  <!-- The field (M x N) is the planted rectangle with half a spacing of border, as the farmer knows
       it: its corner and orientation in the map follow from the world args. Localisation does not
       use them: it estimates the row direction from the data. -->
  <include file="$(find orchard_mapping)/launch/scouting.launch">
    <arg name="field_origin_x" value="$(eval -0.5 * float(tree_spacing) * cos(radians(float(row_angle))) + 0.5 * float(row_spacing) * sin(radians(float(row_angle))))"/>
    <arg name="field_origin_y" value="$(eval -0.5 * float(tree_spacing) * sin(radians(float(row_angle))) - 0.5 * float(row_spacing) * cos(radians(float(row_angle))))"/>
    <arg name="field_yaw" value="$(arg row_angle)"/>
  </include>

  <node pkg="orchard_bringup" type="scout_and_map" name="scout_and_map" output="screen" required="$(arg required)">
    <rosparam command="load" file="$(find orchard_bringup)/config/scout_and_map.yaml"/>
    <rosparam command="load" file="$(arg mission_overlay)" if="$(eval mission_overlay != '')"/>
    <rosparam command="load" file="$(find orchard_bringup)/config/scouting.yaml" ns="scouting"/>
    <param name="scouting/fov_horizontal" value="$(arg fov_horizontal)"/>
    <param name="scouting/margin" value="$(arg margin)"/>
    <param name="field_length" value="$(eval int(trees_per_row) * float(tree_spacing))"/>
    <param name="field_width" value="$(eval int(rows) * float(row_spacing))"/>
    <param name="tallest_tree" value="$(arg height_max)"/>
    <param name="lane_pass" value="$(arg lane_pass)"/>
    <param name="output" value="$(arg output)"/>
  </node>
</launch>
