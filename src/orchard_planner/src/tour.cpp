#include "orchard_planner/tour.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

namespace orchard_planner
{
namespace
{
double dist(const Vec3& a, const Pose& b)
{
  const double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

double dist(const Pose& a, const Pose& b)
{
  return dist(Vec3{ a.x, a.y, a.z }, b);
}
}  // namespace

std::string TourConfig::validate() const
{
  if (ordering != "snake" && ordering != "tsp" && ordering != "given")
    return "ordering = '" + ordering + "': must be snake, tsp or given";
  if (two_opt_max_passes < 0 || two_opt_max_passes > 10000)
  {
    std::ostringstream s;
    s << "two_opt_max_passes = " << two_opt_max_passes << ": must be in [0, 10000]";
    return s.str();
  }
  return "";
}

double straightTourLength(const std::vector<TourWaypoint>& waypoints, const Vec3& start,
                          const std::vector<std::size_t>& order, bool closed)
{
  if (order.empty())
    return 0.0;
  double length = dist(start, waypoints[order.front()].pose);
  for (std::size_t i = 1; i < order.size(); ++i)
    length += dist(waypoints[order[i - 1]].pose, waypoints[order[i]].pose);
  if (closed)
    length += dist(start, waypoints[order.back()].pose);
  return length;
}

namespace
{
using Lanes = std::map<int, std::vector<std::size_t>>;

// Along-lane direction (rad): the principal axis of the positions about their lane means
// (pooled); with one waypoint per lane, across the line through the lane means.
double alongLaneAngle(const std::vector<TourWaypoint>& waypoints, const Lanes& lanes)
{
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  std::vector<std::pair<double, double>> means;
  for (const auto& lane : lanes)
  {
    double mx = 0.0, my = 0.0;
    for (std::size_t i : lane.second)
      mx += waypoints[i].pose.x, my += waypoints[i].pose.y;
    mx /= lane.second.size(), my /= lane.second.size();
    means.emplace_back(mx, my);
    for (std::size_t i : lane.second)
    {
      const double dx = waypoints[i].pose.x - mx, dy = waypoints[i].pose.y - my;
      sxx += dx * dx, sxy += dx * dy, syy += dy * dy;
    }
  }
  if (sxx + syy > 1e-12)
    return 0.5 * std::atan2(2.0 * sxy, sxx - syy);
  if (means.size() < 2)
    return 0.0;
  double cx = 0.0, cy = 0.0;
  for (const auto& m : means)
    cx += m.first, cy += m.second;
  cx /= means.size(), cy /= means.size();
  double mxx = 0.0, mxy = 0.0, myy = 0.0;
  for (const auto& m : means)
  {
    const double dx = m.first - cx, dy = m.second - cy;
    mxx += dx * dx, mxy += dx * dy, myy += dy * dy;
  }
  return 0.5 * std::atan2(2.0 * mxy, mxx - myy) + 0.5 * M_PI;
}

// Each lane's waypoints sorted along (cos angle, sin angle), ties by id; lanes in index order.
std::vector<std::vector<std::size_t>> sortAlongLanes(const std::vector<TourWaypoint>& waypoints, const Lanes& lanes,
                                                     double angle)
{
  const double ux = std::cos(angle), uy = std::sin(angle);
  std::vector<std::vector<std::size_t>> sorted;
  for (const auto& lane : lanes)
  {
    std::vector<std::size_t> v = lane.second;
    std::stable_sort(v.begin(), v.end(), [&](std::size_t i, std::size_t j) {
      const double si = ux * waypoints[i].pose.x + uy * waypoints[i].pose.y;
      const double sj = ux * waypoints[j].pose.x + uy * waypoints[j].pose.y;
      if (std::fabs(si - sj) > 1e-9)
        return si < sj;
      return waypoints[i].id < waypoints[j].id;
    });
    sorted.push_back(v);
  }
  return sorted;
}
}  // namespace

std::vector<std::size_t> snakeOrder(const std::vector<TourWaypoint>& waypoints, const Vec3& start)
{
  Lanes lanes;
  for (std::size_t i = 0; i < waypoints.size(); ++i)
    lanes[waypoints[i].lane].push_back(i);
  if (lanes.empty())
    return {};
  const std::vector<std::vector<std::size_t>> sorted =
      sortAlongLanes(waypoints, lanes, alongLaneAngle(waypoints, lanes));

  // Of the four ways to start (first or last lane, forwards or backwards), the shortest.
  std::vector<std::size_t> best;
  double best_length = std::numeric_limits<double>::infinity();
  for (int lane_order = 0; lane_order < 2; ++lane_order)
    for (int first_forward = 1; first_forward >= 0; --first_forward)
    {
      std::vector<std::size_t> order;
      bool forward = first_forward == 1;
      for (std::size_t l = 0; l < sorted.size(); ++l)
      {
        const std::vector<std::size_t>& lane = sorted[lane_order == 0 ? l : sorted.size() - 1 - l];
        if (forward)
          order.insert(order.end(), lane.begin(), lane.end());
        else
          order.insert(order.end(), lane.rbegin(), lane.rend());
        forward = !forward;
      }
      const double length = straightTourLength(waypoints, start, order, false);
      if (length < best_length - 1e-9)
      {
        best_length = length;
        best = order;
      }
    }
  return best;
}

std::vector<std::size_t> nearestNeighbourOrder(const std::vector<TourWaypoint>& waypoints, const Vec3& start)
{
  std::vector<std::size_t> order;
  std::vector<bool> used(waypoints.size(), false);
  Pose here{ start.x, start.y, start.z, 0.0 };
  for (std::size_t n = 0; n < waypoints.size(); ++n)
  {
    std::size_t best = 0;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < waypoints.size(); ++i)
    {
      if (used[i])
        continue;
      const double d = dist(here, waypoints[i].pose);
      if (d < best_d)
        best_d = d, best = i;
    }
    used[best] = true;
    order.push_back(best);
    here = waypoints[best].pose;
  }
  return order;
}

int twoOpt(const std::vector<TourWaypoint>& waypoints, const Vec3& start, bool closed, int max_passes,
           std::vector<std::size_t>* order)
{
  std::vector<std::size_t>& o = *order;
  const std::size_t n = o.size();
  const Pose origin{ start.x, start.y, start.z, 0.0 };
  auto at = [&](long k) -> const Pose& { return k < 0 ? origin : waypoints[o[static_cast<std::size_t>(k)]].pose; };
  int passes = 0;
  bool improved = true;
  while (improved && passes < max_passes)
  {
    improved = false;
    ++passes;
    for (std::size_t i = 0; i + 1 < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j)
      {
        const Pose& before = at(static_cast<long>(i) - 1);
        double delta = dist(before, at(j)) - dist(before, at(i));
        if (j + 1 < n)
          delta += dist(at(i), at(j + 1)) - dist(at(j), at(j + 1));
        else if (closed)
          delta += dist(at(i), origin) - dist(at(j), origin);
        if (delta < -1e-9)
        {
          std::reverse(o.begin() + i, o.begin() + j + 1);
          improved = true;
        }
      }
  }
  return passes;
}

std::string orderWaypoints(const std::vector<TourWaypoint>& waypoints, const Vec3& start, const TourConfig& config,
                           std::vector<std::size_t>* order)
{
  const std::string error = config.validate();
  if (!error.empty())
    return error;
  if (config.ordering == "snake")
    *order = snakeOrder(waypoints, start);
  else if (config.ordering == "tsp")
  {
    *order = nearestNeighbourOrder(waypoints, start);
    twoOpt(waypoints, start, config.return_to_start, config.two_opt_max_passes, order);
  }
  else
  {
    order->resize(waypoints.size());
    for (std::size_t i = 0; i < waypoints.size(); ++i)
      (*order)[i] = i;
  }
  return "";
}

TourResult planTour(const Planner& planner, const Pose& start, const std::vector<TourWaypoint>& waypoints,
                    const TourConfig& config, const PlanOptions& options)
{
  TourResult tour;
  const Vec3 origin{ start.x, start.y, start.z };
  tour.error = orderWaypoints(waypoints, origin, config, &tour.order);
  if (!tour.error.empty())
    return tour;
  if (!planner.hasMap())
  {
    tour.error = "no map";
    return tour;
  }
  tour.straight_length = straightTourLength(waypoints, origin, tour.order, config.return_to_start);
  Pose here = start;
  int here_index = -1;
  auto leg = [&](int to, const Pose& target) {
    TourSegment segment;
    segment.from = here_index;
    segment.to = to;
    segment.result = planner.plan(here, target, options);
    tour.total_planning_time += segment.result.planning_time;
    const bool ok = segment.result.ok();
    if (ok)
    {
      tour.total_length += segment.result.length;
      ++tour.succeeded;
      here = target;
      here_index = to;
    }
    else
      ++tour.failed;
    tour.segments.push_back(std::move(segment));
    return ok;
  };
  for (std::size_t index : tour.order)
    if (!leg(static_cast<int>(index), waypoints[index].pose))
      tour.skipped.push_back(index);
  if (config.return_to_start)
    leg(-1, start);
  return tour;
}

}  // namespace orchard_planner
