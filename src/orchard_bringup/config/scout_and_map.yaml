# The scout-and-map mission (nodes/scout_and_map, private namespace): fly the scouting waypoints,
# map, localise (paper sec. 4.1-4.3), optionally fly the lane pass, localise again, evaluate.
# Format of each comment: (type, unit, range) meaning.
speed: 2.0                     # (float, m/s, >= 0) cruise speed of every fly_to goal; 0 = the drone's maximum
tolerance: 0.1                 # (float, m, >= 0) fly_to position tolerance; 0 = the drone's default
lane_pass: true                # (bool) after scouting, fly the lanes with the camera horizontal to map the
                               #   trunks (the top view cannot reach them within the 3 m range)
lane_speed: 1.0                # (float, m/s, > 0) speed along the lanes (0.07 m between frames at 15 Hz)
settle_time: 1.5               # (float, s of ROS time, >= 0) wait after a flight before localising (> the
                               #   mapping nodelet's publish_period)
goal_timeout: 120.0            # (float, s of wall time, > 0) give up on one fly_to goal after this
match_distance: 0.75           # (float, m, > 0) an estimate farther than this from every true stem is spurious
                               #   (half the default tree spacing)
plot: true                     # (bool) write top_view.png
world_param_ns: /orchard_sim/world  # (str) namespace of the simulator's world args recorded in
                               #   localisation.json; '' = none (a real flight without the simulator)
