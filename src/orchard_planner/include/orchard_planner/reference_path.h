// A reference for the shortest collision-free path, for tests and benchmarks (independent of the
// planner's search, sharing only its collision checks): A* over a fine grid, then shortcut.
// ROS-free.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <vector>

#include "orchard_planner/planner.h"

namespace orchard_planner
{
namespace detail
{
inline double distanceBetween(const Vec3& a, const Vec3& b)
{
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
}
}  // namespace detail

/// Reference path length: A* over a grid of states free by the collision radius plus half a grid
/// step (26-connected, so every step is collision-free), then shortcut with the planner's own
/// dense check: a valid path, an upper bound of the shortest. Returns NaN when no grid path exists.
/// The distance map must cover radius + half a step (the default grid_cell's margin does).
class ReferencePath
{
public:
  ReferencePath(const Planner& planner, double cell) : planner_(planner), cell_(cell)
  {
    const Box3& b = planner.bounds();
    origin_ = b.min;
    n_[0] = static_cast<int>(std::floor((b.max.x - b.min.x) / cell)) + 1;
    n_[1] = static_cast<int>(std::floor((b.max.y - b.min.y) / cell)) + 1;
    n_[2] = static_cast<int>(std::floor((b.max.z - b.min.z) / cell)) + 1;
    valid_.assign(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2], -1);
  }

  /// Length (m) of the reference path a -> b, NaN when there is none; *vertices (optional) gets it.
  double length(const Vec3& a, const Vec3& b, std::vector<Vec3>* vertices = nullptr)
  {
    if (segmentOk(a, b))
    {
      if (vertices)
        *vertices = { a, b };
      return detail::distanceBetween(a, b);
    }
    const long s = nearestValid(a), g = nearestValid(b);
    if (s < 0 || g < 0)
      return std::nan("");
    if (!segmentOk(a, centre(s)) || !segmentOk(centre(g), b))
      return std::nan("");
    std::vector<Vec3> path = { a };
    if (!astar(s, g, &path))
      return std::nan("");
    path.push_back(b);
    // Shortcut: from each kept vertex, the farthest vertex reachable in a straight line.
    std::vector<Vec3> kept = { path.front() };
    std::size_t i = 0;
    while (i + 1 < path.size())
    {
      std::size_t j = i + 1;
      for (std::size_t k = path.size() - 1; k > i + 1; --k)
        if (segmentOk(path[i], path[k]))
        {
          j = k;
          break;
        }
      kept.push_back(path[j]);
      i = j;
    }
    double len = 0.0;
    for (std::size_t k = 1; k < kept.size(); ++k)
      len += detail::distanceBetween(kept[k - 1], kept[k]);
    if (vertices)
      *vertices = kept;
    return len;
  }

private:
  bool segmentOk(const Vec3& a, const Vec3& b) const
  {
    return planner_.checkPath({ Pose{ a.x, a.y, a.z, 0.0 }, Pose{ b.x, b.y, b.z, 0.0 } }, nullptr);
  }
  long index(int i, int j, int k) const { return (static_cast<long>(k) * n_[1] + j) * n_[0] + i; }
  Vec3 centre(long id) const
  {
    const int i = static_cast<int>(id % n_[0]), j = static_cast<int>((id / n_[0]) % n_[1]),
              k = static_cast<int>(id / (static_cast<long>(n_[0]) * n_[1]));
    return Vec3{ origin_.x + i * cell_, origin_.y + j * cell_, origin_.z + k * cell_ };
  }
  bool valid(long id)
  {
    signed char& v = valid_[static_cast<std::size_t>(id)];
    // Free by the radius plus half the longest grid step: every step between two valid cells is
    // then collision-free too (triangle inequality), so the reference path is a valid path.
    if (v < 0)
      v = planner_.bounds().contains(centre(id)) &&
                  planner_.distanceMap().isFree(centre(id), planner_.config().collisionRadius() + 0.5 * std::sqrt(3.0) * cell_) ?
              1 :
              0;
    return v == 1;
  }
  long nearestValid(const Vec3& p)
  {
    const int i0 = static_cast<int>(std::lround((p.x - origin_.x) / cell_));
    const int j0 = static_cast<int>(std::lround((p.y - origin_.y) / cell_));
    const int k0 = static_cast<int>(std::lround((p.z - origin_.z) / cell_));
    long best = -1;
    double best_d = 1e9;
    for (int di = -2; di <= 2; ++di)
      for (int dj = -2; dj <= 2; ++dj)
        for (int dk = -2; dk <= 2; ++dk)
        {
          const int i = i0 + di, j = j0 + dj, k = k0 + dk;
          if (i < 0 || j < 0 || k < 0 || i >= n_[0] || j >= n_[1] || k >= n_[2])
            continue;
          const long id = index(i, j, k);
          if (!valid(id))
            continue;
          const double d = detail::distanceBetween(centre(id), p);
          if (d < best_d)
            best_d = d, best = id;
        }
    return best;
  }
  bool astar(long s, long g, std::vector<Vec3>* out)
  {
    // Dense arrays, reset through the list of touched cells after each search.
    if (cost_.empty())
    {
      cost_.assign(valid_.size(), std::numeric_limits<float>::infinity());
      parent_.assign(valid_.size(), -1);
    }
    struct Reset
    {
      std::vector<float>& cost;
      std::vector<long>& touched;
      ~Reset()
      {
        for (long v : touched)
          cost[static_cast<std::size_t>(v)] = std::numeric_limits<float>::infinity();
        touched.clear();
      }
    } reset{ cost_, touched_ };
    typedef std::pair<float, long> Item;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
    const Vec3 goal = centre(g);
    cost_[s] = 0.0f;
    touched_.push_back(s);
    open.push(Item(static_cast<float>(detail::distanceBetween(centre(s), goal)), s));
    while (!open.empty())
    {
      const Item top = open.top();
      open.pop();
      const long u = top.second;
      const float cu = cost_[u];
      if (top.first > cu + static_cast<float>(detail::distanceBetween(centre(u), goal)) + 1e-4f)
        continue;  // stale
      if (u == g)
      {
        std::vector<Vec3> cells;
        for (long v = g;; v = parent_[v])
        {
          cells.push_back(centre(v));
          if (v == s)
            break;
        }
        out->insert(out->end(), cells.rbegin(), cells.rend());
        return true;
      }
      const int i = static_cast<int>(u % n_[0]), j = static_cast<int>((u / n_[0]) % n_[1]),
                k = static_cast<int>(u / (static_cast<long>(n_[0]) * n_[1]));
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj)
          for (int dk = -1; dk <= 1; ++dk)
          {
            if (!di && !dj && !dk)
              continue;
            const int a = i + di, b = j + dj, c = k + dk;
            if (a < 0 || b < 0 || c < 0 || a >= n_[0] || b >= n_[1] || c >= n_[2])
              continue;
            const long v = index(a, b, c);
            if (!valid(v))
              continue;
            const float cv = cu + static_cast<float>(cell_ * std::sqrt(static_cast<double>(di * di + dj * dj + dk * dk)));
            if (cost_[v] <= cv)
              continue;
            if (std::isinf(cost_[v]))
              touched_.push_back(v);
            cost_[v] = cv;
            parent_[v] = u;
            open.push(Item(cv + static_cast<float>(detail::distanceBetween(centre(v), goal)), v));
          }
    }
    return false;
  }

  const Planner& planner_;
  double cell_;
  Vec3 origin_;
  int n_[3];
  std::vector<signed char> valid_;
  std::vector<float> cost_;
  std::vector<long> parent_, touched_;
};

}  // namespace orchard_planner
