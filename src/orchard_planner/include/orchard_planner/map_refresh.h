// When the planner reads a newer map. Reading a map (the mapper serialises its octree, the
// planner parses it and rebuilds the distance map) grows with the orchard: a few tenths of a
// second on the default world, 15-26 s on a 10 x 30 tree one on a busy 2-core VM. The policy bounds the
// share of wall time spent on it: after a read that took t seconds, the next waits at least
// t (1 - share) / share, and never less than a fixed minimum interval. The obstacles that matter
// (trees) were mapped before the first plan, so a map some seconds old plans as well as the newest.
// ROS-free: times are plain seconds of a monotonic clock.
#pragma once

#include <string>

namespace orchard_planner
{
class MapRefreshPolicy
{
public:
  /// min_interval: s >= 0 between reads; max_share: (0, 1], 1 = no wait beyond min_interval.
  /// Throws std::invalid_argument outside those ranges.
  MapRefreshPolicy(double min_interval = 0.0, double max_share = 1.0);

  /// True when a map should be read at time `now`: none was read yet, or interval() has passed
  /// since the last read ended.
  bool due(double now) const;
  /// Records a read (fetch, parse and distance map build) from `start` to `end`.
  void recordRead(double start, double end);
  /// The wait after the last read: max(min_interval, cost (1 - max_share) / max_share).
  double interval() const;
  /// Wall time of the last read (s); 0 before the first.
  double lastCost() const { return last_cost_; }
  bool hasRead() const { return has_read_; }
  /// "min_rebuild_interval 0.0 s, map_refresh_share 0.10".
  std::string describe() const;

private:
  double min_interval_, max_share_;
  double last_end_ = 0.0, last_cost_ = 0.0;
  bool has_read_ = false;
};

}  // namespace orchard_planner
