// What the mapping node did with the clouds it received: the counters it reports and the
// periodic summary of its log. ROS-free: times are seconds of the caller's wall clock.
#pragma once

#include <cstddef>
#include <string>

namespace orchard_mapping
{
/// What became of one cloud.
enum class CloudOutcome
{
  kInserted,
  kWithoutPoints,  ///< well formed, every point NaN or Inf (nothing within the camera's range)
  kMalformed,      ///< refused by the message checks
  kNoTransform,    ///< no usable sensor pose at the cloud's stamp
};

/// The outcome of an insertion by the reason it returned: "" inserted, a reason starting with
/// "no finite point" (cloudToMap's, insertCloud's) without points, any other reason malformed.
CloudOutcome insertionOutcome(const std::string& why);

/// Counters since the node started.
struct CloudCounters
{
  std::size_t clouds_inserted = 0, clouds_dropped_malformed = 0, clouds_dropped_tf = 0;
  std::size_t clouds_without_points = 0;  ///< well formed, every point NaN (nothing within range)
  std::size_t points_inserted = 0;
  double insert_seconds = 0.0;  ///< insertion (conversion + ray casting + update) wall time
};

class CloudTally
{
public:
  /// A summary is due summary_period seconds after the last one (or the start).
  explicit CloudTally(double summary_period = 30.0) : summary_period_(summary_period) {}

  /// Starts the first summary window (the node's start).
  void start(double now) { window_start_ = now; }
  /// Counts a cloud that was not inserted (any outcome but kInserted); returns how many such
  /// clouds of that outcome so far.
  std::size_t dropped(CloudOutcome outcome);
  /// Counts an inserted cloud: its points kept and the seconds it took. True when a summary is due.
  bool inserted(std::size_t points, double seconds, double now);
  /// The summary of the window that ends now (clouds, mean time, counters, the map's nodes);
  /// starts the next window.
  std::string takeSummary(double now, std::size_t map_nodes);

  const CloudCounters& counters() const { return counters_; }

private:
  double summary_period_;
  double window_start_ = 0.0;
  std::size_t window_clouds_ = 0;
  double window_seconds_ = 0.0;
  CloudCounters counters_;
};

}  // namespace orchard_mapping
