"""The ROS names the flight client uses. All are relative: they resolve in the node's namespace,
so a launch file's <remap> or ns= moves them; a node at the root namespace gets /drone/fly_to,
/odom, ... (the names the simulator, the mapping nodes and the real drone's driver offer).

ROS-free, so a unit test can check that none is global."""

# The drone (the simulator or a real drone's driver).
FLY_TO = "drone/fly_to"                          # orchard_msgs/FlyTo action
TAKEOFF = "drone/takeoff"                        # std_srvs/Trigger
LAND = "drone/land"                              # std_srvs/Trigger
ODOM = "odom"                                    # nav_msgs/Odometry
CAMERA_ENABLE = "camera/enable"                  # std_srvs/SetBool
DEPTH_CAMERA_INFO = "camera/depth/camera_info"   # sensor_msgs/CameraInfo, when ~scouting/fov_horizontal <= 0

# The mapping nodes (orchard_mapping).
SCOUTING_WAYPOINTS = "scouting/get_scouting_waypoints"    # orchard_msgs/GetScoutingWaypoints
LOCALISE_TREES = "tree_localisation/localise_trees"       # orchard_msgs/LocaliseTrees; its node's parameters
                                                          #   (centre_method, ground_z) are beside it
LANE_WAYPOINTS = "trees/lane_waypoints"                   # geometry_msgs/PoseArray, latched
SAVE_MAP = "octomap_server/save_map"                      # orchard_msgs/SaveMap
MAP_CENTRES = "octomap_point_cloud_centers"               # sensor_msgs/PointCloud2, latched

# The simulator only: a real flight has no publisher on these and no world parameters.
COLLISIONS = "sim/collisions"                    # orchard_msgs/CollisionEvent
GROUND_TRUTH_TREES = "sim/ground_truth/trees"    # orchard_msgs/TreeArray, latched
WORLD_PARAM_NS = "/orchard_sim/world"            # default of ~world_param_ns

# The services the scouting flight waits for before it starts.
SCOUTING_SERVICES = (TAKEOFF, LAND, CAMERA_ENABLE, SCOUTING_WAYPOINTS, LOCALISE_TREES, SAVE_MAP)
