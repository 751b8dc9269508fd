#include "orchard_planner/clearance_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <queue>
#include <unordered_map>

namespace orchard_planner
{
namespace
{
double distance(const Vec3& a, const Vec3& b)
{
  const double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// Weighted A*: the heuristic counts this many times the straight distance, so the search dives
// towards the goal instead of flooding a long lane; its grid path is at most this factor longer,
// and pulling it taut takes that back. Measured in bench_planner on the 10 x 30 world: 1.0 gave a
// median of 14 ms, 1.1 5 ms at the same length (1.011 x the best), 1.2 2 ms at 1.017 x (max 1.064).
constexpr float kHeuristicWeight = 1.1f;

struct Step
{
  long offset;
  float cost;
};
/// Sets the touched costs back to infinity when a search ends.
struct ResetOnExit
{
  std::vector<float>& cost;
  std::vector<std::size_t>& touched;
  ~ResetOnExit()
  {
    for (std::size_t id : touched)
      cost[id] = std::numeric_limits<float>::infinity();
    touched.clear();
  }
};

/// The 26 neighbours' index offsets in a grid of `dims` and the lengths of the steps to them.
std::vector<Step> neighbourSteps(const int* dims, double cell)
{
  std::vector<Step> steps;
  for (int dk = -1; dk <= 1; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di)
        if (di || dj || dk)
          steps.push_back(Step{ (static_cast<long>(dk) * dims[1] + dj) * dims[0] + di,
                                static_cast<float>(cell * std::sqrt(static_cast<double>(di * di + dj * dj + dk * dk))) });
  return steps;
}
}  // namespace

double ClearanceGrid::margin(double cell)
{
  return 0.5 * std::sqrt(3.0) * cell;
}

void ClearanceGrid::build(const DistanceMap& map, const Box3& bounds, double cell, double radius)
{
  cell_ = cell;
  origin_ = Vec3{ bounds.min.x - cell, bounds.min.y - cell, bounds.min.z - cell };
  const double extent[3] = { bounds.max.x - bounds.min.x, bounds.max.y - bounds.min.y, bounds.max.z - bounds.min.z };
  for (int a = 0; a < 3; ++a)
    dims_[a] = static_cast<int>(std::floor(extent[a] / cell + 1e-9)) + 1 + 2;
  spare_.assign(static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2], 0.0f);
  free_count_ = 0;
  for (int k = 1; k + 1 < dims_[2]; ++k)
    for (int j = 1; j + 1 < dims_[1]; ++j)
      for (int i = 1; i + 1 < dims_[0]; ++i)
      {
        const std::size_t id = index(i, j, k);
        const Vec3 c = centre(id);
        if (!bounds.contains(c))
          continue;
        const double spare = map.clearance(c) - radius;
        if (spare > 0.0)
        {
          spare_[id] = static_cast<float>(spare);
          ++free_count_;
        }
      }
}

Vec3 ClearanceGrid::centre(std::size_t id) const
{
  const std::size_t plane = static_cast<std::size_t>(dims_[0]) * dims_[1];
  const int k = static_cast<int>(id / plane), j = static_cast<int>((id % plane) / dims_[0]),
            i = static_cast<int>(id % dims_[0]);
  return Vec3{ origin_.x + i * cell_, origin_.y + j * cell_, origin_.z + k * cell_ };
}

std::vector<std::pair<std::size_t, float>> ClearanceGrid::connections(const Vec3& p, bool from_p,
                                                                      const SegmentFree& segment_free) const
{
  std::vector<std::pair<std::size_t, float>> near;
  const int ci = static_cast<int>(std::lround((p.x - origin_.x) / cell_));
  const int cj = static_cast<int>(std::lround((p.y - origin_.y) / cell_));
  const int ck = static_cast<int>(std::lround((p.z - origin_.z) / cell_));
  const int r = connect_cells;
  for (int k = std::max(1, ck - r); k <= std::min(dims_[2] - 2, ck + r); ++k)
    for (int j = std::max(1, cj - r); j <= std::min(dims_[1] - 2, cj + r); ++j)
      for (int i = std::max(1, ci - r); i <= std::min(dims_[0] - 2, ci + r); ++i)
      {
        const std::size_t id = index(i, j, k);
        if (spare_[id] > 0.0f)
          near.emplace_back(id, static_cast<float>(distance(p, centre(id))));
      }
  std::sort(near.begin(), near.end(), [](const std::pair<std::size_t, float>& a, const std::pair<std::size_t, float>& b) {
    return a.second < b.second;
  });
  // The few nearest cells in sight are enough: the search picks the best of them; checking
  // every one would cost more than the search.
  constexpr std::size_t kEnough = 4;
  std::vector<std::pair<std::size_t, float>> linked;
  for (const auto& n : near)
  {
    const Vec3 c = centre(n.first);
    if (from_p ? segment_free(p, c) : segment_free(c, p))
      linked.push_back(n);
    if (linked.size() >= kEnough)
      break;
  }
  return linked;
}

bool ClearanceGrid::search(const Vec3& start, const Vec3& goal, const SegmentFree& segment_free,
                           std::vector<Vec3>* path) const
{
  last_expansions_ = 0;
  if (!ready())
    return false;
  const auto sources = connections(start, true, segment_free);
  if (sources.empty())
    return false;
  const auto targets = connections(goal, false, segment_free);
  if (targets.empty())
    return false;
  std::unordered_map<std::size_t, float> to_goal(targets.begin(), targets.end());

  const std::vector<Step> steps = neighbourSteps(dims_, cell_);
  const float inf = std::numeric_limits<float>::infinity();
  // Costs and parents live in arrays of the grid's size, reused between searches and reset
  // through the list of cells touched (a fresh array per search would cost more than the search).
  std::lock_guard<std::mutex> hold(scratch_->lock);
  std::vector<float>& cost = scratch_->cost;
  std::vector<long>& parent = scratch_->parent;
  std::vector<std::size_t>& touched = scratch_->touched;
  if (cost.size() != spare_.size())
  {
    cost.assign(spare_.size(), inf);
    parent.assign(spare_.size(), -1);
  }
  const ResetOnExit reset{ cost, touched };
  typedef std::pair<float, std::size_t> Item;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  auto heuristic = [&](std::size_t id) { return kHeuristicWeight * static_cast<float>(distance(centre(id), goal)); };
  for (const auto& s : sources)
    if (s.second < cost[s.first])
    {
      touched.push_back(s.first);
      cost[s.first] = s.second;
      parent[s.first] = -1;
      open.push(Item(s.second + heuristic(s.first), s.first));
    }
  float best = inf;
  long best_cell = -1;
  while (!open.empty() && open.top().first < best)
  {
    const Item top = open.top();
    open.pop();
    const std::size_t u = top.second;
    const float cu = cost[u];
    if (top.first > cu + heuristic(u) + 1e-4f)
      continue;  // a stale entry
    ++last_expansions_;
    const auto goal_link = to_goal.find(u);
    if (goal_link != to_goal.end() && cu + goal_link->second < best)
    {
      best = cu + goal_link->second;
      best_cell = static_cast<long>(u);
    }
    for (const Step& s : steps)
    {
      const std::size_t v = static_cast<std::size_t>(static_cast<long>(u) + s.offset);
      const float cv = cu + s.cost;
      // Every point of the step is at least (spare_u + spare_v - length) / 2 beyond the radius
      // (a blocked cell, or the padding, has no spare: its clearance bound says nothing).
      if (spare_[v] <= 0.0f || spare_[v] + spare_[u] <= s.cost || cost[v] <= cv)
        continue;
      if (cost[v] == inf)
        touched.push_back(v);
      cost[v] = cv;
      parent[v] = static_cast<long>(u);
      open.push(Item(cv + heuristic(v), v));
    }
  }
  if (best_cell < 0)
    return false;
  std::vector<Vec3> reversed = { goal };
  for (long v = best_cell; v >= 0; v = parent[static_cast<std::size_t>(v)])
    reversed.push_back(centre(static_cast<std::size_t>(v)));
  reversed.push_back(start);
  path->assign(reversed.rbegin(), reversed.rend());
  return true;
}

}  // namespace orchard_planner
