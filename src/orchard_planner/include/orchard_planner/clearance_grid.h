// A coarse 3D grid over the planning bounds whose cells are free with a margin, and A* on it:
// the planner's first try for a hop whose straight line is blocked (a lane change). Between
// parallel rows the shortest way is usually out of the lane's end, along the headland and into
// the next lane, or over the row: a sampling planner finds one of these at random, a search over
// the grid finds the shortest of them at the grid's resolution, and the planner then pulls it
// taut with exact segment checks.
//
// Each cell holds the distance map's clearance lower bound at its centre minus the collision
// radius (its spare). A step of length L between two cells is taken when their spares add up to
// more than L: every point of the step is then at least (spare_u + spare_v - L) / 2 beyond the
// radius (triangle inequality from both ends), so no segment is checked during the search. Start
// and goal connect to nearby free cells through segments checked by the caller's function.
// ROS-free.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include "orchard_planner/distance_map.h"

namespace orchard_planner
{
class ClearanceGrid
{
public:
  /// Straight-segment check for the connections of start and goal to the grid.
  using SegmentFree = std::function<bool(const Vec3&, const Vec3&)>;

  /// The spares of a grid of `cell` (m) over `bounds` (cell centres from bounds.min on, inside
  /// the bounds) for a sphere of `radius`. Build the distance map with a radius of at least
  /// radius + margin(cell): its distances are capped above that, and a diagonal step needs spares
  /// of margin(cell) on average.
  void build(const DistanceMap& map, const Box3& bounds, double cell, double radius);
  bool ready() const { return !spare_.empty(); }
  /// Half the longest step between neighbours: cell * sqrt(3) / 2 (m).
  static double margin(double cell);

  /// Grid path start -> goal (26-connected, step costs = their lengths, weighted A* with 1.1 x the
  /// Euclidean distance: at most 1.1 x the shortest on the grid): start, cell centres, goal; false when start or goal has no free cell in sight
  /// within `connect_cells` cells or no grid path joins them.
  bool search(const Vec3& start, const Vec3& goal, const SegmentFree& segment_free, std::vector<Vec3>* path) const;

  double cell() const { return cell_; }
  std::size_t cells() const { return spare_.size(); }
  std::size_t freeCells() const { return free_count_; }
  /// Cells expanded by the last search() (for the benchmark; not thread-safe to read).
  std::size_t lastExpansions() const { return last_expansions_; }

  int connect_cells = 2;  ///< how far (cells) around start and goal a connecting cell may be

private:
  /// (i, j, k) of the padded grid (a one-cell border of blocked cells keeps searches inside).
  std::size_t index(int i, int j, int k) const
  {
    return (static_cast<std::size_t>(k) * dims_[1] + static_cast<std::size_t>(j)) * dims_[0] + static_cast<std::size_t>(i);
  }
  Vec3 centre(std::size_t id) const;
  /// Free cells within connect_cells of p with a checked segment to p (p first when `from_p`),
  /// nearest first, with their distances.
  std::vector<std::pair<std::size_t, float>> connections(const Vec3& p, bool from_p, const SegmentFree& segment_free) const;

  struct Scratch
  {
    std::mutex lock;
    std::vector<float> cost;
    std::vector<long> parent;
    std::vector<std::size_t> touched;
  };
  std::shared_ptr<Scratch> scratch_ = std::make_shared<Scratch>();  // search() state, one search at a time
  std::vector<float> spare_;  // m, clearance lower bound beyond the radius at the centre; 0 = blocked
  std::size_t free_count_ = 0;
  mutable std::size_t last_expansions_ = 0;
  int dims_[3] = { 0, 0, 0 };  // padded
  Vec3 origin_;                // centre of padded cell (1, 1, 1) = bounds.min
  double cell_ = 0.0;
};

}  // namespace orchard_planner
