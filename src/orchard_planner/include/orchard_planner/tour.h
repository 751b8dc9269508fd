// Visiting order of the data-collection waypoints (paper figure 5) and the planned tour through
// them (section 4.4: the drone flies between the rows from waypoint to waypoint).
//
// Orderings:
//  * "snake": lane by lane in lane-index order, along each lane in the direction opposite to
//    the previous lane's (boustrophedon). The along-lane direction is the principal axis of the
//    waypoints' positions about their lane means (no assumption that lanes follow the map axes).
//    Of the four ways to start (first or last lane, either end), the one with the shortest
//    straight-line tour from the start position is taken. Both rows of a lane are visited in one
//    pass along it.
//  * "tsp": nearest neighbour from the start position, then 2-opt (open tour from the start, or
//    closed when return_to_start), on straight-line distances. Ignores lanes.
//  * "given": the input order.
// ROS-free.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "orchard_planner/planner.h"

namespace orchard_planner
{
struct TourWaypoint
{
  Pose pose;
  int lane = 0;  ///< lane index (snake ordering): lanes are visited in index order
  int id = -1;   ///< caller's id (tree id), carried through
};

struct TourConfig
{
  std::string ordering = "snake";  ///< snake | tsp | given
  bool return_to_start = false;    ///< plan a last segment back to the start
  int two_opt_max_passes = 50;     ///< [0, 10000]: full 2-opt passes at most ("tsp")

  std::string validate() const;
};

/// Visiting order (indices into waypoints) by lane snake, see above.
std::vector<std::size_t> snakeOrder(const std::vector<TourWaypoint>& waypoints, const Vec3& start);
/// Nearest neighbour from start.
std::vector<std::size_t> nearestNeighbourOrder(const std::vector<TourWaypoint>& waypoints, const Vec3& start);
/// Improves *order in place by 2-opt moves (segment reversals); returns the passes made.
int twoOpt(const std::vector<TourWaypoint>& waypoints, const Vec3& start, bool closed, int max_passes,
           std::vector<std::size_t>* order);
/// Straight-line length of start -> order... (-> start when closed).
double straightTourLength(const std::vector<TourWaypoint>& waypoints, const Vec3& start,
                          const std::vector<std::size_t>& order, bool closed);
/// The order for config.ordering ("" and an error when the ordering is unknown).
std::string orderWaypoints(const std::vector<TourWaypoint>& waypoints, const Vec3& start, const TourConfig& config,
                           std::vector<std::size_t>* order);

struct TourSegment
{
  int from = -1;  ///< waypoint index, -1 = the start pose
  int to = -1;    ///< waypoint index, -1 = the start pose (return)
  PlanResult result;
};

struct TourResult
{
  std::string error;                ///< "" unless the tour could not be attempted (bad config, no map)
  std::vector<std::size_t> order;   ///< visiting order (indices into waypoints)
  std::vector<TourSegment> segments;
  std::vector<std::size_t> skipped; ///< waypoints whose segment failed: the next segment starts from the last reached pose
  double total_length = 0.0;        ///< m, of the successful segments
  double total_planning_time = 0.0; ///< s
  double straight_length = 0.0;     ///< m, straight-line length of the same order (a lower bound)
  std::size_t succeeded = 0, failed = 0;
};

/// Orders the waypoints and plans every segment from the start pose through them.
TourResult planTour(const Planner& planner, const Pose& start, const std::vector<TourWaypoint>& waypoints,
                    const TourConfig& config, const PlanOptions& options = PlanOptions());

}  // namespace orchard_planner
