// Scouting waypoints over a rectangular orchard: the paper's section 4.1, eq. 1, and the
// boustrophedon ("row by row in alternating directions") visiting order of its figure 4.
//
// ROS-free: plain structs in, plain structs out; errors are returned as text, never logged.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace orchard_mapping
{
/// Parameters of the scouting flight (orchard_bringup/config/scouting.yaml, sent in each request).
/// Defaults are the paper's.
struct ScoutingConfig
{
  double fov_horizontal_deg = 87.0;  ///< FoV_h of the depth camera (deg, (0, 180)); D435i depth 1280x720: 87
  double gimbal_angle_deg = 90.0;    ///< camera angle w.r.t. the horizontal (deg, (0, 90]); 90 = straight down
  double clearance = 0.5;            ///< h_d - h_tree_max (m, (0, 100]); paper: 0.5 (sec. 4.1)
  double margin = 0.0;               ///< extra border flown around the field (m, [0, 1000])
  std::size_t max_waypoints = 100000;  ///< refuse plans with more waypoints than this ([1, 1e7])

  /// "" when every field is valid, else a message naming the first bad field and its range.
  std::string validate() const;
};

/// The M x N field in its own frame: x in [0, length], y in [0, width], ground at z = 0.
struct ScoutingField
{
  double length = 0.0;        ///< M: extent along the field x axis (m, > 0)
  double width = 0.0;         ///< N: extent along the field y axis (m, > 0)
  double tallest_tree = 0.0;  ///< h_tree_max (m, >= 0)

  std::string validate() const;
};

/// One scouting pose in the field frame.
struct ScoutingWaypoint
{
  double x = 0.0, y = 0.0, z = 0.0;  ///< m; z = h_d above the ground
  double yaw = 0.0;                  ///< rad, heading along the line being flown
  double gimbal_pitch = 0.0;         ///< rad, 0 = horizontal, pi/2 = straight down
};

struct ScoutingPlan
{
  double step_length = 0.0;   ///< SL of eq. 1 (m)
  double altitude = 0.0;      ///< h_d (m)
  std::size_t lines = 0;      ///< number of parallel lines flown
  std::size_t per_line = 0;   ///< waypoints on each line
  bool lines_along_x = true;  ///< lines run along the field x axis (the longer side)
  std::vector<ScoutingWaypoint> waypoints;  ///< in visiting order
  double path_length = 0.0;   ///< length of the polyline through the waypoints (m)
};

/// Eq. 1: SL = 2 tan(FoV_h / 2) (h_d - h_tree_max) / sin(gimbal_angle). Angles in degrees.
/// No validation: use ScoutingConfig::validate() first (planScouting does).
double stepLength(double fov_horizontal_deg, double gimbal_angle_deg, double drone_height,
                  double tallest_tree);

/// Grid of waypoints SL apart covering the field grown by config.margin, flown line by line in
/// alternating directions (the distance-optimal order on a grid), lines along the longer side.
/// Returns "" and fills *plan, or returns the reason (bad field, bad config, too many waypoints).
std::string planScouting(const ScoutingField& field, const ScoutingConfig& config, ScoutingPlan* plan);

/// Length of the polyline through the waypoints (m).
double pathLength(const std::vector<ScoutingWaypoint>& waypoints);

/// Pose of the field frame in the map: origin of the field corner (m) and yaw of its x axis (rad).
struct FieldPose
{
  double x = 0.0, y = 0.0, yaw = 0.0;
};

/// Waypoints of the field frame expressed in the map (positions rotated and shifted, yaw added).
std::vector<ScoutingWaypoint> toMap(const std::vector<ScoutingWaypoint>& waypoints, const FieldPose& pose);

}  // namespace orchard_mapping
