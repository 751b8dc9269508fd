# Scouting flight (paper sec. 4.1, eq. 1): SL = 2 tan(FoV_h / 2) (h_d - h_tree_max) / sin(gimbal_angle),
# h_d = h_tree_max + clearance. Read by scout_and_map and the mission (private namespace ~scouting)
# and sent in the orchard_msgs/GetScoutingWaypoints request to orchard_mapping's scouting_node; the
# same defaults as orchard_mapping::ScoutingConfig.
# Format of each comment: (type, unit, range) meaning.
fov_horizontal: 87.0           # (float, deg, (0, 180)) FoV_h of the depth camera: the D435i's 87 at 1280x720;
                               #   <= 0 = read it from camera/depth/camera_info
gimbal_angle: 90.0             # (float, deg, (0, 90]) camera angle to the horizontal; 90 = straight down
clearance: 0.5                 # (float, m, (0, 100]) h_d - h_tree_max; the paper's 0.5 m
margin: 0.0                    # (float, m, [0, 1000]) extra border flown around the field
