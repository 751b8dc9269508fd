<launch>
  <!-- Scouting waypoints service (paper sec. 4.1, eq. 1). The field frame's corner and yaw in the map
       place the waypoints; the request carries the field size, tallest tree, FoV, gimbal angle,
       clearance and margin. -->
  <arg name="frame_id" default="map"/>
  <arg name="field_origin_x" default="0.0" doc="m"/>
  <arg name="field_origin_y" default="0.0" doc="m"/>
  <arg name="field_yaw" default="0.0" doc="deg"/>
  <node pkg="orchard_mapping" type="scouting_node" name="scouting" output="screen">
    <param name="frame_id" value="$(arg frame_id)"/>
    <param name="field_origin_x" value="$(arg field_origin_x)"/>
    <param name="field_origin_y" value="$(arg field_origin_y)"/>
    <param name="field_yaw" value="$(arg field_yaw)"/>
  </node>
</launch>
