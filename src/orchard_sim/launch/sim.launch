<launch>
  <!-- World, drone and simulated D435i alone (orchard_sim sim_node). World args are the same on
       every launch file that starts the simulator; their defaults equal config/world.yaml's
       (checked by test/unit/test_launch_defaults.py). -->
  <arg name="rows" default="3" doc="tree rows"/>
  <arg name="trees_per_row" default="5" doc="planting slots per row"/>
  <arg name="row_spacing" default="4.0" doc="m between row centre lines"/>
  <arg name="tree_spacing" default="1.5" doc="m between trees along a row"/>
  <arg name="row_angle" default="0.0" doc="degrees between the rows and the map x axis"/>
  <arg name="missing" default="0" doc="trees removed at random"/>
  <arg name="height_min" default="1.5" doc="m, shortest tree"/>
  <arg name="height_max" default="3.0" doc="m, tallest tree"/>
  <arg name="seed" default="0" doc="world seed"/>
  <arg name="season" default="leafy" doc="leafy | leafless"/>
  <arg name="day" default="0" doc="lighting of the day (sun, intensity, colour temperature)"/>
  <arg name="ground_clutter" default="0.0" doc="0..1: a drip line, clods and grass tufts along the rows (real ground)"/>
  <arg name="output" default="" doc="folder for the world's ground truth (empty: not written)"/>

  <arg name="real_time_factor" default="1.0" doc="sim s per wall s; 0 = as fast as possible"/>
  <arg name="camera_enabled" default="true" doc="render the D435i streams from the start"/>
  <arg name="depth_width" default="1280"/>
  <arg name="depth_height" default="720"/>
  <arg name="color_width" default="1280"/>
  <arg name="color_height" default="720"/>
  <arg name="fps" default="15" doc="Hz, both streams"/>
  <arg name="world_config" default="$(find orchard_sim)/config/world.yaml"/>
  <arg name="drone_config" default="$(find orchard_sim)/config/drone.yaml"/>
  <arg name="camera_config" default="$(find orchard_sim)/config/camera.yaml"/>
  <arg name="sim_config" default="$(find orchard_sim)/config/sim.yaml"/>

  <param name="/use_sim_time" value="true"/>

  <node pkg="orchard_sim" type="sim_node" name="orchard_sim" output="screen" required="true">
    <rosparam command="load" file="$(arg world_config)" ns="world"/>
    <rosparam command="load" file="$(arg drone_config)" ns="drone"/>
    <rosparam command="load" file="$(arg camera_config)" ns="camera"/>
    <rosparam command="load" file="$(arg sim_config)" ns="sim"/>
    <param name="world/rows" value="$(arg rows)"/>
    <param name="world/trees_per_row" value="$(arg trees_per_row)"/>
    <param name="world/row_spacing" value="$(arg row_spacing)"/>
    <param name="world/tree_spacing" value="$(arg tree_spacing)"/>
    <param name="world/row_angle" value="$(arg row_angle)"/>
    <param name="world/missing" value="$(arg missing)"/>
    <param name="world/height_min" value="$(arg height_min)"/>
    <param name="world/height_max" value="$(arg height_max)"/>
    <param name="world/seed" value="$(arg seed)"/>
    <param name="world/season" value="$(arg season)"/>
    <param name="world/day" value="$(arg day)"/>
    <param name="world/ground_clutter" value="$(arg ground_clutter)" type="double"/>
    <param name="sim/real_time_factor" value="$(arg real_time_factor)"/>
    <param name="sim/camera_enabled" value="$(arg camera_enabled)"/>
    <param name="camera/depth/width" value="$(arg depth_width)"/>
    <param name="camera/depth/height" value="$(arg depth_height)"/>
    <param name="camera/depth/fps" value="$(arg fps)"/>
    <param name="camera/color/width" value="$(arg color_width)"/>
    <param name="camera/color/height" value="$(arg color_height)"/>
    <param name="camera/color/fps" value="$(arg fps)"/>
    <param name="output" value="$(arg output)"/>
  </node>
</launch>
