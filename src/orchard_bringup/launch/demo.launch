<launch>
  <!-- `make demo`: the simulator plus the scripted scouting flight (until mission.launch exists).
       World args as on every launch file that starts the simulator. -->
  <arg name="rows" default="3"/>
  <arg name="trees_per_row" default="5"/>
  <arg name="row_spacing" default="4.0"/>
  <arg name="tree_spacing" default="1.5"/>
  <arg name="row_angle" default="0.0"/>
  <arg name="missing" default="0"/>
  <arg name="height_min" default="1.5"/>
  <arg name="height_max" default="3.0"/>
  <arg name="seed" default="0"/>
  <arg name="season" default="leafy"/>
  <arg name="day" default="0"/>
  <arg name="output" default="$(env PWD)/results/demo"/>
  <arg name="real_time_factor" default="0" doc="0 = as fast as the renderer allows"/>
  <arg name="depth_width" default="640"/>
  <arg name="depth_height" default="480"/>
  <arg name="color_width" default="640"/>
  <arg name="color_height" default="480"/>
  <arg name="fps" default="6" doc="Hz; the D435i's lowest rate keeps the headless demo short"/>

  <include file="$(find orchard_sim)/launch/sim.launch" pass_all_args="true"/>
  <node pkg="orchard_bringup" type="demo_flight" name="demo_flight" output="screen" required="true">
    <param name="output" value="$(arg output)"/>
  </node>
</launch>
