# The mission executive (nodes/mission, private namespace). Format of each comment:
# (type, unit, range) meaning. Paper sections: scouting 4.1-4.2, localisation 4.3, between-row
# flight 4.4, data collection 5. The launch file adds field_length, field_width, tallest_tree
# (from the world args), scouting/* (config/scouting.yaml) and output.

# --- scouting flight, localisation and lane pass (orchard_bringup.flight, as scout_and_map)
speed: 2.0                     # (float, m/s, >= 0) sec. 4.2 cruise speed of the scouting goals; 0 = the drone's maximum
tolerance: 0.1                 # (float, m, >= 0) fly_to position tolerance while scouting; 0 = the drone's default
lane_pass: true                # (bool) sec. 4.3 after scouting, fly the lanes with the camera horizontal so the
                               #   trunks are mapped and the tree centres meet the paper's 0.05 m
lane_speed: 1.0                # (float, m/s, > 0) speed along the lanes
settle_time: 1.5               # (float, s of sim time, >= 0) wait after a flight before localising (> the mapping
                               #   nodelet's publish_period)
goal_timeout: 120.0            # (float, s of wall time, > 0) give up on one fly_to goal after this (scouting and
                               #   collection)
match_distance: 0.75           # (float, m, > 0) sec. 8 an estimate farther than this from every true stem is spurious
world_param_ns: /orchard_sim/world  # (str) namespace of the simulator's world args recorded in mission.json and
                               #   localisation.json; '' = none (a real flight without the simulator)
ready_timeout: 300.0           # (float, s of wall time, > 0) wait this long for the simulator, mapping and planner
plan_call_timeout: 60.0        # (float, s of wall time, > 0) /plan_path must answer within its time limit plus this
bag_compression: lz4           # (str, none|lz4|bz2) chunk compression of OUTPUT/mission.bag: lz4 writes the default
                               #   mission's 0.88 GB bag as 0.30 GB for ~1.5 s of CPU in all (beyond the paper)
min_free_space_mb: 200.0       # (float, MB, >= 0) the output disk must keep this free: below it the recording halts
                               #   at once (mission.bag closed whole with what it holds; mission.json, the map, the
                               #   fusion's tables and the report still fit) and the mission flies on; 0 = unwatched
pcp_frames_topic: /camera/depth/color/points  # (str) PCP's input (perception.launch pcp_input): the frames it is sent
                               #   while recording, counted against its answers on /pcp/detections
yolo_frames_topic: /camera/color/image_raw    # (str) YOLO's input, counted against /yolo/detections
perception_silence_timeout: 30.0  # (float, s of wall time, > 0) a perception method that leaves the frames sent to it
                               #   unanswered this long, or whose node is gone, is reported stopped (the mission
                               #   goes on without it)

# --- data collection (orchard_bringup.mission.config.MissionConfig; unknown keys are refused) ---
collection:
  record_time: 2.0             # (float, s of sim time, (0, 3600]) sec. 5 RGB-D recorded at each waypoint (at 3 Hz:
                               #   6 frames per tree; the paper's height evaluation needs each tree more than once)
  settle_time: 0.5             # (float, s of sim time, [0, 600]) hover with the camera on before recording
  speed: 1.0                   # (float, m/s, (0, 20]) sec. 4.4 speed along the planned between-row paths
  tolerance: 0.1               # (float, m, (0, 5]) fly_to tolerance at the intermediate poses of a path
  waypoint_tolerance: 0.05     # (float, m, (0, 5]) fly_to tolerance at a data-collection waypoint
  gimbal_pitch: 0.0            # (float, rad, [-pi/2, pi/2]) sec. 5 camera pitch at the waypoints: horizontal
  plan_attempts:               # sec. 4.4 tried in order per segment until one plans; then the waypoint is skipped
    - {planner: RRTConnect, time_limit: 1.0}        # (str, s (0, 600]) the planner's default, fast
    - {planner: BITstar, time_limit: 3.0}           # retry: another planner, more time
    - {planner: InformedRRTstar, time_limit: 5.0}   # last try
  path_simplify_tolerance: 0.02  # (float, m, [0, 0.5]) path poses within this of the line through their
                                 #   neighbours are dropped (one fly_to goal per 0.25 m pose would stop the
                                 #   drone at each); below the planner's 0.1 m safety margin
  camera_in_transit: false     # (bool) render the camera between waypoints too; off: only at the hovers (faster;
                               #   the planner keeps planning on the map of the scouting and lane pass)
  max_consecutive_fly_failures: 2  # (int, -, [1, 1000]) after this many aborted segments in a row, return home
  reverse_if_closer: true      # (bool) fly the snake from its end nearer to the drone
  return_altitude: 1.5         # (float, m, (0, 100]) altitude of the planned path home (the take-off altitude);
                               #   if no path is found the drone climbs to the scouting altitude and flies home above
                               #   the trees
  inject_plan_failure: []      # (list of int, tour indices >= 0) fault test: these waypoints' first
                               #   inject_plan_failure_attempts plan attempts ask for a goal 1000 m up, which
                               #   /plan_path refuses (GOAL_OUT_OF_BOUNDS)
  inject_plan_failure_attempts: -1  # (int, -, [-1, 1000]) how many first attempts fail there; -1 = all
  max_range: 3.0               # (float, m, (0, 100]) sec. 9 depth range: a waypoint is paired with the tree it faces
                               #   within this distance
  hfov_deg: 87.0               # (float, deg, (0, 180)) D435i depth horizontal FoV, for the same pairing. Not the
                               #   view the waypoints are placed for: mission.launch's collection_hfov/vfov give
                               #   tree_localisation PCP's ROI (orchard_pcp config/pcp.yaml roi/*), sec. 6
  fusion_timeout: 10.0         # (float, s of wall time, [0, 3600]) wait for /tree_fusion/save; missing is recorded
  trail_step: 0.2              # (float, m, (0, 10]) spacing of the flown paths kept in mission.json
