# planner_node parameters (private namespace). Types, units and ranges; the defaults are those of
# PlannerConfig (include/orchard_planner/planner_config.h). Paper section 4.4 flew between the rows
# with MoveIt on the OctoMap; this planner uses OMPL directly on the same map.

# --- collision model: the drone is a sphere ---------------------------------------------------
drone_radius: 0.3            # (double, m, (0, 10]) radius of the sphere around the drone's centre
safety_margin: 0.1           # (double, m, [0, 10]) extra distance kept from every obstacle voxel;
                             #   keep drone_radius + safety_margin <= orchard_mapping's collection
                             #   drone_radius + clearance (0.5 m), or the waypoints it places are refused
unknown_as_occupied: false   # (bool) unknown (never observed) voxels count as obstacles

# --- planner ----------------------------------------------------------------------------------
planner: RRTConnect          # (string) RRTConnect | RRTstar | InformedRRTstar | BITstar; a request's
                             #   `planner` field overrides it
time_limit: 1.0              # (double, s, (0, 600]) solve time: RRTConnect's attempts share it (they
                             #   usually need a few ms each), the optimising planners use all of it;
                             #   a request's `time_limit` > 0 overrides it
attempts: 4                  # (int, [1, 100]) RRTConnect runs (each simplified) within time_limit; the
                             #   shortest path is kept
local_margin: 3.0            # (double, m, [0, 1000]) every other RRTConnect attempt searches only the
                             #   box around start and goal grown by this much in x, y (between long
                             #   rows the trees meet at the near or the far row end about equally
                             #   often); 0 = always the whole bounds
range: 0.0                   # (double, m, [0, 1000]) RRT extension length; 0 = OMPL's default
                             #   (0.2 x the longest side of the bounds)
try_direct: true             # (bool) try the straight segment start -> goal before planning
grid_cell: 0.2               # (double, m, 0 or [0.05, 2]) RRTConnect's hops whose straight line is
                             #   blocked (lane changes) first search a grid of this cell size over the
                             #   distance map (A*, then pulled taut); OMPL runs only when it finds no
                             #   path; 0 = always OMPL (the paper's section 4.4 used MoveIt's OMPL alone)
simplify: true               # (bool) OMPL PathSimplifier: shortcuts, vertex reduction, B-spline smoothing
simplify_time: 0.1           # (double, s, (0, 60]) time given to each simplification

# --- output path ------------------------------------------------------------------------------
interpolation_step: 0.25     # (double, m, (0, 10]) the returned waypoints are at most this far apart

# --- state space: x, y = the map's known extent +/- bounds_margin, z = altitude limits ------------
altitude_min: 0.5            # (double, m, map frame, [-1000, 1000)) lowest allowed drone centre
altitude_max: 4.0            # (double, m, map frame, (altitude_min, 1000]) highest allowed drone
                             #   centre (the scouting altitude, tallest tree + 0.5 m, must fit)
bounds_margin: 1.0           # (double, m, [0, 100]) how far beyond the mapped extent x, y may go

# --- collision checking -----------------------------------------------------------------------
motion_check_fraction: 0.5   # (double, (0, 0.5]) motion check step as a fraction of the voxel size
max_distance_map_cells: 20000000  # (int, [1e4, 2e9]) distance map cell budget (4 bytes + 1 bit each): a larger
                             #   planning volume is checked on a 2x, 4x, ... coarser, conservative map

# --- node -------------------------------------------------------------------------------------
frame_id: map                # (string) frame of the map, of requests (empty = this) and of the paths
map_file: ""                 # (string) .bt / .ot map loaded at start; "" = wait for octomap_binary
min_rebuild_interval: 0.0    # (double, s, >= 0) a request reads a newer map from octomap_binary at most this
                             #   often (a map with the same bytes is not parsed again; one with the same
                             #   obstacles keeps the distance map); 0 = as map_refresh_share allows
map_refresh_share: 0.1       # (double, [0.01, 1]) at most this share of wall time goes to reading maps: after
                             #   a read that took t s (the mapper's serialisation, parsing, the distance map),
                             #   the next waits t (1 - share) / share (15-26 s -> 135-231 s on a 10 x 30 tree
                             #   orchard's 25 M-node map); 1 = every request reads the newest map.
                             #   The trees are mapped by the scouting flight before the first request
map_on_request: true         # (bool) subscribe to octomap_binary only while a request reads the map
                             #   (the mapper's latched map then costs one serialisation per request,
                             #   not one per map update); false = stay subscribed
map_wait: 2.0                # (double, s of wall time, [0, 60]) how long a request waits for the
                             #   latched map (none: the previous map, or NO_MAP without one)
