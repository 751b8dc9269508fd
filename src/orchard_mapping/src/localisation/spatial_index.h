// Private to the localisation sources: cell keys, union-find and a bucket grid of the plane, the
// spatial helpers the localisation stages share.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <unordered_map>
#include <vector>

namespace orchard_mapping
{
namespace localisation
{
inline std::int64_t cellKey(std::int64_t i, std::int64_t j) { return (i << 32) ^ (j & 0xffffffffll); }

// Union-find over indices.
struct DisjointSets
{
  std::vector<std::size_t> parent;
  explicit DisjointSets(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::size_t find(std::size_t a)
  {
    while (parent[a] != a)
      a = parent[a] = parent[parent[a]];
    return a;
  }
  void unite(std::size_t a, std::size_t b)
  {
    a = find(a);
    b = find(b);
    if (a != b)
      parent[std::max(a, b)] = std::min(a, b);
  }
};

// Points of the plane bucketed in square cells, for radius queries. Holds references to x and y.
class PlaneGrid
{
public:
  PlaneGrid(const std::vector<double>& x, const std::vector<double>& y, double cell) : x_(x), y_(y), cell_(cell)
  {
    for (std::size_t k = 0; k < x.size(); ++k)
      cells_[cellKey(index(x[k]), index(y[k]))].push_back(k);
  }
  // Calls f(k) for every point k within radius of (px, py) (radius <= cell).
  template <class F>
  void forNear(double px, double py, double radius, F f) const
  {
    const double r2 = radius * radius;
    const std::int64_t ci = index(px), cj = index(py);
    for (std::int64_t di = -1; di <= 1; ++di)
      for (std::int64_t dj = -1; dj <= 1; ++dj)
      {
        auto it = cells_.find(cellKey(ci + di, cj + dj));
        if (it == cells_.end())
          continue;
        for (std::size_t k : it->second)
        {
          const double dx = x_[k] - px, dy = y_[k] - py;
          if (dx * dx + dy * dy <= r2)
            f(k);
        }
      }
  }

private:
  std::int64_t index(double v) const { return static_cast<std::int64_t>(std::floor(v / cell_)); }
  const std::vector<double>& x_;
  const std::vector<double>& y_;
  double cell_;
  std::unordered_map<std::int64_t, std::vector<std::size_t>> cells_;
};

}  // namespace localisation
}  // namespace orchard_mapping
