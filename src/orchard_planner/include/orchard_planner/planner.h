// 3D path planning for the drone against the OctoMap with OMPL (the paper flies between the rows
// with MoveIt on the OctoMap, section 4.4; this replaces MoveIt with OMPL used directly).
//
// State space: R^3 (x, y, z), bounded by the map's known extent grown by a margin in x and y and
// by altitude limits in z. Yaw is not a planning dimension (the drone is a sphere): the returned
// waypoints interpolate it from the start's yaw to the goal's along the path length.
// Validity: DistanceMap::isFree with the collision radius (drone radius + safety margin).
// Motions: checked along the segment at steps of at most motion_check_fraction * voxel; where the
// distance map certifies a larger free ball around a checked point, the next check is at the
// edge of that ball (the segment between is free by the triangle inequality).
// Planners: RRTConnect (default: first A* on the clearance grid, pulled taut and its corners
// relaxed; only when that finds no path up to `attempts` OMPL runs, every other one inside a window
// around start and goal, each simplified and pulled taut, the shortest kept), RRT*, Informed RRT*,
// BIT* (one run for the whole time limit); a free straight segment is taken as it is (try_direct).
// Every solution is re-checked densely (every step of at most that size, no skipping) before it
// is returned; a path that fails is refused, never returned.
// ROS-free: plain structs in and out, errors as status + text.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <octomap/OcTree.h>

#include "orchard_planner/clearance_grid.h"
#include "orchard_planner/distance_map.h"
#include "orchard_planner/planner_config.h"

namespace orchard_planner
{
struct Pose
{
  double x = 0.0, y = 0.0, z = 0.0, yaw = 0.0;  ///< m, rad (map frame)
};

enum class PlanStatus
{
  SUCCESS,
  INVALID_REQUEST,      ///< non-finite pose, unknown planner name, bad time limit
  NO_MAP,               ///< no map set yet
  START_OUT_OF_BOUNDS,
  GOAL_OUT_OF_BOUNDS,
  START_IN_COLLISION,
  GOAL_IN_COLLISION,
  NO_SOLUTION_IN_TIME,  ///< the planner found no exact solution within the time limit
  PATH_INVALID,         ///< a solution failed the dense re-check and was refused
};

/// "SUCCESS", "START_IN_COLLISION", ...
const char* toString(PlanStatus status);

struct PlanResult
{
  PlanStatus status = PlanStatus::NO_MAP;
  std::string message;        ///< what happened, e.g. "goal (3.0, 1.0, 1.2) in collision: 0.12 m from ..."
  std::vector<Pose> path;     ///< start .. goal, consecutive waypoints at most interpolation_step apart
  double length = 0.0;        ///< m, sum of the segment lengths
  double planning_time = 0.0; ///< s, wall time of plan() (checks, solve, simplification, re-check)
  double solve_time = 0.0;    ///< s, of that inside the OMPL planner
  double min_clearance = 0.0; ///< m, lower bound of the distance from the path to the nearest obstacle voxel
                              ///< (>= the collision radius; clamped at the distance map's maximum)
  std::string planner;        ///< the planner that solved it ("direct" when the straight segment was free)
  std::size_t raw_vertices = 0;  ///< vertices of the solution before simplification
  bool ok() const { return status == PlanStatus::SUCCESS; }
};

/// Per-request overrides (PlanPath's `planner` and `time_limit`): empty / <= 0 keep the config's.
struct PlanOptions
{
  std::string planner;
  double time_limit = 0.0;
};

class Planner
{
public:
  /// Throws std::invalid_argument with validate()'s text when the config is invalid.
  explicit Planner(const PlannerConfig& config = PlannerConfig());
  ~Planner();
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;

  /// "" or the reason; a change of radius or unknown_as_occupied rebuilds the distance map.
  std::string setConfig(const PlannerConfig& config);
  const PlannerConfig& config() const { return config_; }

  /// Copies the map, sets the state bounds from it and builds the distance map and the clearance
  /// grid (the expensive step: a few tenths of a second for a 10 M voxel volume; when the obstacles,
  /// bounds and resolution are those of the previous map, the distance transform and the grid are
  /// kept). Returns "" or the reason.
  std::string setMap(const octomap::OcTree& tree);
  /// The same, taking the map without a copy.
  std::string setMap(std::unique_ptr<octomap::OcTree> tree);
  bool hasMap() const { return distance_.ready(); }
  /// Frees the copy of the map kept for setConfig() (about 40 bytes per octree node: a 25 M-node
  /// orchard map holds a gigabyte); planning goes on, on the distance map. A setConfig() that
  /// changes the collision model then needs setMap() again.
  void releaseMap() { map_.reset(); }

  PlanResult plan(const Pose& start, const Pose& goal, const PlanOptions& options = PlanOptions()) const;

  /// State bounds of the current map (valid after setMap()).
  const Box3& bounds() const { return bounds_; }
  const DistanceMap& distanceMap() const { return distance_; }
  /// The clearance grid of RRTConnect's first try (not ready when grid_cell = 0).
  const ClearanceGrid& clearanceGrid() const { return grid_; }
  /// Step (m) of the motion checks and of the dense re-check: motion_check_fraction * voxel.
  double checkStep() const;

  /// Is this point a valid state (inside the bounds, collision radius free)?
  bool isValid(const Vec3& p) const;
  /// Dense re-check of a polyline: every point at most checkStep() apart along every segment is a
  /// valid state. On failure *why says where. min_clearance (optional) gets the smallest
  /// clearance lower bound met.
  bool checkPath(const std::vector<Pose>& path, std::string* why, double* min_clearance = nullptr) const;

private:
  struct Ompl;
  PlannerConfig config_;
  std::unique_ptr<octomap::OcTree> map_;  // copy of the last map (the distance map is rebuilt from it)
  DistanceMap distance_;
  ClearanceGrid grid_;
  std::uint64_t grid_revision_ = 0;  // the distance map revision, bounds and radius grid_ was built for
  Box3 grid_bounds_;
  double grid_radius_ = 0.0;
  Box3 bounds_;
  std::unique_ptr<Ompl> ompl_;

  std::string rebuild();
  std::unique_ptr<Ompl> makeSpace(const Box3& box) const;
  /// RRTConnect's window around start and goal grown by local_margin (nullptr when it would
  /// cover most of the bounds).
  std::unique_ptr<Ompl> localSpace(const Vec3& a, const Vec3& b) const;
  /// SUCCESS, or the status and message of a request that cannot be planned.
  PlanStatus checkRequest(const Pose& start, const Pose& goal, const PlanOptions& options, std::string* name,
                          double* time_limit, std::string* message) const;
  /// The OMPL planner's solutions, simplified ones first, shortest first; false and *failure
  /// when it found none in time.
  bool solveWithOmpl(const std::string& name, const Vec3& a, const Vec3& b, double time_limit,
                     std::chrono::steady_clock::time_point t0, PlanResult* result,
                     std::vector<std::vector<Vec3>>* candidates, std::string* failure) const;
  /// Interpolates the candidates in order and keeps the first that passes the dense re-check.
  bool acceptFirstValid(const std::vector<std::vector<Vec3>>& candidates, const Pose& start, const Pose& goal,
                        PlanResult* result, std::string* why) const;
};

/// Length (m) of a polyline.
double pathLength(const std::vector<Pose>& path);

/// Points on the segments of `vertices` so that consecutive ones are at most `step` apart (the
/// vertices are kept); yaw goes from the first vertex's to the last's in proportion to the
/// distance travelled, by the shorter way round.
std::vector<Pose> interpolatePath(const std::vector<Vec3>& vertices, double step, double yaw_start, double yaw_goal);

}  // namespace orchard_planner
