#include "orchard_mapping/cloud_tally.h"

#include <cstdio>
#include <vector>

namespace orchard_mapping
{
CloudOutcome insertionOutcome(const std::string& why)
{
  if (why.empty())
    return CloudOutcome::kInserted;
  if (why.rfind("no finite point", 0) == 0)
    return CloudOutcome::kWithoutPoints;
  return CloudOutcome::kMalformed;
}

std::size_t CloudTally::dropped(CloudOutcome outcome)
{
  switch (outcome)
  {
    case CloudOutcome::kWithoutPoints:
      return ++counters_.clouds_without_points;
    case CloudOutcome::kMalformed:
      return ++counters_.clouds_dropped_malformed;
    case CloudOutcome::kNoTransform:
      return ++counters_.clouds_dropped_tf;
    case CloudOutcome::kInserted:
      break;
  }
  return 0;
}

bool CloudTally::inserted(std::size_t points, double seconds, double now)
{
  ++counters_.clouds_inserted;
  counters_.points_inserted += points;
  counters_.insert_seconds += seconds;
  ++window_clouds_;
  window_seconds_ += seconds;
  return now - window_start_ >= summary_period_;
}

std::string CloudTally::takeSummary(double now, std::size_t map_nodes)
{
  const char* format = "%zu clouds in the last %.0f s, %.1f ms each (tf + conversion + insertion); %zu inserted, %zu "
                       "malformed, %zu without tf, %zu without a valid point since start; %zu nodes";
  const double mean_ms = window_clouds_ > 0 ? 1e3 * window_seconds_ / window_clouds_ : 0.0;
  const CloudCounters& c = counters_;
  std::vector<char> text(256);
  for (int pass = 0; pass < 2; ++pass)
  {
    const int n = std::snprintf(text.data(), text.size(), format, window_clouds_, now - window_start_, mean_ms,
                                c.clouds_inserted, c.clouds_dropped_malformed, c.clouds_dropped_tf,
                                c.clouds_without_points, map_nodes);
    if (n < 0 || static_cast<std::size_t>(n) < text.size())
      break;
    text.resize(static_cast<std::size_t>(n) + 1);
  }
  window_start_ = now;
  window_clouds_ = 0;
  window_seconds_ = 0.0;
  return std::string(text.data());
}

}  // namespace orchard_mapping
