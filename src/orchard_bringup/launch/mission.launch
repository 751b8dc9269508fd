<launch>
  <!-- The whole OrchardScout mission in the simulator, headless: take off, scout and map
       (paper sec. 4.1-4.2), localise trees and rows with the lane pass (sec. 4.3), plan and fly the
       data-collection waypoints between the rows (sec. 4.4), record RGB-D at each (sec. 5), return,
       land; then OUTPUT/mission.bag, map.bt, trees.csv, localisation.json, mission.json,
       mission_top_view.png and the report. -->
  <!-- World args: the same on every launch file that starts the simulator (DESIGN.md). -->
  <arg name="rows" default="3"/>
  <arg name="trees_per_row" default="5"/>
  <arg name="row_spacing" default="4.0" doc="m"/>
  <arg name="tree_spacing" default="1.5" doc="m"/>
  <arg name="row_angle" default="0.0" doc="deg between the rows and the map x axis"/>
  <arg name="missing" default="0" doc="trees removed at random"/>
  <arg name="height_min" default="1.5" doc="m"/>
  <arg name="height_max" default="3.0" doc="m (h_tree_max of eq. 1)"/>
  <arg name="seed" default="0"/>
  <arg name="season" default="leafy" doc="leafy | leafless"/>
  <arg name="day" default="0" doc="lighting"/>
  <arg name="ground_clutter" default="0.0" doc="0..1: a drip line, clods and grass tufts along the rows (real ground)"/>
  <arg name="output" default="$(env HOME)/.ros/orchard_mission" doc="folder for bag, map, mission.json, report"/>
  <!-- Simulator and camera: 848x480 depth keeps the D435i's 87 deg FoV (640x480 is a 71 deg crop,
       and eq. 1 would need 187 scouting waypoints instead of 104); colour 640x480 (the simulator's
       other D435i mode besides 1280x720; YOLO resizes to 416x416 anyway); 3 Hz keeps the default
       mission short on a 2-core machine. -->
  <arg name="real_time_factor" default="0" doc="sim s per wall s; 0 = as fast as rendering allows"/>
  <arg name="depth_width" default="848"/>
  <arg name="depth_height" default="480"/>
  <arg name="color_width" default="640"/>
  <arg name="color_height" default="480"/>
  <arg name="fps" default="3" doc="Hz, both streams (sim time)"/>
  <arg name="camera_config" default="$(find orchard_sim)/config/camera.yaml" doc="the simulated D435i's YAML"/>
  <!-- Mapping, planning, perception, mission. -->
  <arg name="resolution" default="0.05" doc="m, voxel size of the map"/>
  <arg name="fov_horizontal" default="0" doc="deg, FoV_h of eq. 1; 0 = from /camera/depth/camera_info"/>
  <arg name="margin" default="0.0" doc="m, border flown around the field"/>
  <arg name="lane_pass" default="true" doc="fly the lanes after scouting to map the trunks (sec. 4.3)"/>
  <arg name="perception" default="true" doc="run launch/perception.launch (PCL pipeline, YOLO, fusion) on the camera"/>
  <arg name="record_time" default="2.0" doc="s of sim time recorded at each data-collection waypoint (sec. 5)"/>
  <!-- Data-collection waypoints (orchard_mapping tree_localisation collection/*): the view a whole
       tree must fit is PCP's ROI, not the depth camera's 87x58 deg FoV, or every cluster touches the
       ROI boundary and is rejected as partial (sec. 6, 5 cm margin). The FoV args are twice
       orchard_pcp config/pcp.yaml's roi/half_angle_x_deg (25) and roi/half_angle_y_deg (29), inside
       and equal to the D435i's depth FoV; keep them equal when changing the ROI. collection_fov_margin
       keeps the tree 3 deg inside: 1.0-1.4 deg is the 5 cm boundary margin at 2-2.8 m, the rest
       the near side of the crown top and the lower branches, nearer than the apex and the stem
       base on the tree axis that the placement aims at (on the default mission's clouds, clusters
       2 deg inside missed the margin by 1-1.5 cm there). Trees already at the largest feasible
       stand-off are not moved by it. collection_max_range is the depth range the
       tree axis must stay within: the simulator's depth_max (3 m, sec. 9) binds before PCP's ROI
       z_max (3.5 m). The stand-off is still clamped by the lane (drone radius, clearance and the
       opposite row's crowns): trees too tall for the ROI there are flown at the largest feasible
       stand-off (the waypoint's fits = false). -->
  <arg name="collection_hfov" default="50.0" doc="deg, horizontal view a whole tree must fit (2 x pcp roi/half_angle_x_deg)"/>
  <arg name="collection_vfov" default="58.0" doc="deg, vertical view a whole tree must fit (2 x pcp roi/half_angle_y_deg)"/>
  <arg name="collection_fov_margin" default="3.0" doc="deg, the tree kept this far inside that view (PCP's 5 cm ROI margin + crown)"/>
  <arg name="collection_max_range" default="3.0" doc="m, depth range the tree axis stays within (simulated D435i depth_max)"/>
  <arg name="inject_plan_failure" default="[]" doc="fault test: tour indices whose plan attempts are made to fail"/>
  <arg name="inject_plan_failure_attempts" default="-1" doc="how many first attempts fail there; -1 = all"/>
  <arg name="planner_overlay" default="" doc="optional YAML over orchard_planner's config/planner.yaml"/>
  <arg name="min_free_space_mb" default="200.0" doc="MB the output disk keeps free: below it the recording halts (config/mission.yaml)"/>
  <arg name="mission_overlay" default="" doc="optional YAML over config/mission.yaml"/>
  <arg name="required" default="true" doc="end the launch when the mission ends"/>
  <arg name="rviz" default="false" doc="open rviz with config/mission.rviz (needs a display and rviz)"/>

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
    <arg name="camera_enabled" value="true"/>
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
  <!-- After the include: these override the node's config/tree_localisation.yaml collection keys. -->
  <group ns="tree_localisation">
    <param name="collection/hfov" value="$(arg collection_hfov)"/>
    <param name="collection/vfov" value="$(arg collection_vfov)"/>
    <param name="collection/fov_margin" value="$(arg collection_fov_margin)"/>
    <param name="collection/max_range" value="$(arg collection_max_range)"/>
  </group>
  <!-- The field (M x N) is the planted rectangle with half a spacing of border (as in
       scout_and_map.launch): its corner and orientation follow from the world args. -->
  <include file="$(find orchard_mapping)/launch/scouting.launch">
    <arg name="field_origin_x" value="$(eval -0.5 * float(tree_spacing) * cos(radians(float(row_angle))) + 0.5 * float(row_spacing) * sin(radians(float(row_angle))))"/>
    <arg name="field_origin_y" value="$(eval -0.5 * float(tree_spacing) * sin(radians(float(row_angle))) - 0.5 * float(row_spacing) * cos(radians(float(row_angle))))"/>
    <arg name="field_yaw" value="$(arg row_angle)"/>
  </include>
  <include file="$(find orchard_planner)/launch/planner.launch">
    <arg name="overlay" value="$(arg planner_overlay)"/>
  </include>
  <!-- The scouting altitude is the tallest tree + 0.5 m (eq. 1's clearance): the planner's altitude
       limit (4.0 m in its config) must stay above it with room for the drone, or the flight home
       over the trees is refused in worlds with height_max above 3 m. A planner_overlay decides alone. -->
  <param if="$(eval planner_overlay == '')" name="planner_node/altitude_max"
         value="$(eval max(4.0, float(height_max) + 1.0))"/>
  <include file="$(find orchard_bringup)/launch/perception.launch" if="$(arg perception)">
    <arg name="output" value="$(arg output)"/>
    <arg name="source" value="live"/>
    <arg name="season" value="$(arg season)"/>
  </include>

  <node pkg="orchard_bringup" type="mission" name="mission" output="screen" required="$(arg required)">
    <rosparam command="load" file="$(find orchard_bringup)/config/mission.yaml"/>
    <rosparam command="load" file="$(arg mission_overlay)" if="$(eval mission_overlay != '')"/>
    <rosparam command="load" file="$(find orchard_bringup)/config/scouting.yaml" ns="scouting"/>
    <param name="scouting/fov_horizontal" value="$(arg fov_horizontal)"/>
    <param name="scouting/margin" value="$(arg margin)"/>
    <param name="field_length" value="$(eval int(trees_per_row) * float(tree_spacing))"/>
    <param name="field_width" value="$(eval int(rows) * float(row_spacing))"/>
    <param name="tallest_tree" value="$(arg height_max)"/>
    <param name="lane_pass" value="$(arg lane_pass)"/>
    <param name="collection/record_time" value="$(arg record_time)"/>
    <param name="min_free_space_mb" value="$(arg min_free_space_mb)"/>
    <rosparam param="collection/inject_plan_failure" subst_value="true">$(arg inject_plan_failure)</rosparam>
    <param name="collection/inject_plan_failure_attempts" value="$(arg inject_plan_failure_attempts)"/>
    <param name="output" value="$(arg output)"/>
  </node>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find orchard_bringup)/config/mission.rviz"/>
</launch>
