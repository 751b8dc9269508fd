#include "orchard_planner/map_refresh.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace orchard_planner
{
MapRefreshPolicy::MapRefreshPolicy(double min_interval, double max_share)
  : min_interval_(min_interval), max_share_(max_share)
{
  if (!std::isfinite(min_interval) || min_interval < 0.0)
    throw std::invalid_argument("min_rebuild_interval must be a finite number >= 0 s");
  if (!std::isfinite(max_share) || max_share <= 0.0 || max_share > 1.0)
    throw std::invalid_argument("map_refresh_share must be in (0, 1]");
}

bool MapRefreshPolicy::due(double now) const
{
  return !has_read_ || now - last_end_ >= interval();
}

void MapRefreshPolicy::recordRead(double start, double end)
{
  has_read_ = true;
  last_end_ = end;
  last_cost_ = std::max(0.0, end - start);
}

double MapRefreshPolicy::interval() const
{
  return std::max(min_interval_, last_cost_ * (1.0 - max_share_) / max_share_);
}

std::string MapRefreshPolicy::describe() const
{
  char text[96];
  std::snprintf(text, sizeof text, "min_rebuild_interval %.1f s, map_refresh_share %.2f", min_interval_, max_share_);
  return text;
}

}  // namespace orchard_planner
