// Configuration of the 3D path planner (replaces the paper's MoveIt planning, section 4.4).
// The defaults here are the defaults of config/planner.yaml and of the node; tests construct the
// struct directly. ROS-free.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace orchard_planner
{
/// Names accepted for PlannerConfig::planner (and for the PlanPath request's `planner`).
const std::vector<std::string>& plannerNames();

struct PlannerConfig
{
  // The drone is a sphere: a state is valid when no occupied voxel (and, with
  // unknown_as_occupied, no unknown voxel) comes closer to its centre than
  // drone_radius + safety_margin.
  double drone_radius = 0.3;        ///< m, (0, 10]
  double safety_margin = 0.1;       ///< m, [0, 10]: extra clearance kept from every obstacle voxel
  bool unknown_as_occupied = false; ///< unknown (never observed) space counts as an obstacle

  // Planner.
  std::string planner = "RRTConnect";  ///< RRTConnect | RRTstar | InformedRRTstar | BITstar
  double time_limit = 1.0;             ///< s, (0, 600]: solve time (the optimising planners use all of it)
  double range = 0.0;                  ///< m, [0, 1000]: RRT extension length; 0 = OMPL's choice
  int attempts = 4;                    ///< [1, 100]: RRTConnect is run up to this many times within
                                       ///< time_limit, each solution simplified, the shortest kept
                                       ///< (the optimising planners run once, for all of time_limit)
  double local_margin = 3.0;           ///< m, [0, 1000]: every other RRTConnect attempt searches only the
                                       ///< box around start and goal grown by this much in x, y (0 = never)
  bool try_direct = true;              ///< first try the straight segment start -> goal
  double grid_cell = 0.2;              ///< m, 0 or [0.05, 2]: RRTConnect's hops first search a clearance
                                       ///< grid of this cell size (A*, then pulled taut); OMPL runs
                                       ///< only when it finds no path (0 = always OMPL)
  bool simplify = true;                ///< shortcut + smooth the solution (OMPL PathSimplifier)
  double simplify_time = 0.1;          ///< s, (0, 60]: time given to the simplifier

  // Output path.
  double interpolation_step = 0.25;  ///< m, (0, 10]: the returned waypoints are at most this far apart

  // State space: x, y from the map's known extent grown by bounds_margin, z in [altitude_min,
  // altitude_max] (map frame). Yaw is not planned: it is interpolated from start to goal.
  double altitude_min = 0.5;   ///< m, map frame, [-1000, 1000)
  double altitude_max = 4.0;   ///< m, map frame, (altitude_min, 1000]
  double bounds_margin = 1.0;  ///< m, [0, 100]

  // Collision checking.
  double motion_check_fraction = 0.5;  ///< (0, 0.5]: motion check step as a fraction of the voxel size
  std::size_t max_distance_map_cells = 20000000;  ///< [1e4, 2e9]: above, the distance map is built on a
                                                  ///< 2x, 4x, ... coarser (conservative) copy of the map

  /// "" when every field is inside its range, else "field = value: reason (range)".
  std::string validate() const;
  /// drone_radius + safety_margin (m).
  double collisionRadius() const { return drone_radius + safety_margin; }
  /// One line with every field, for the node's start-up log.
  std::string describe() const;
};

}  // namespace orchard_planner
