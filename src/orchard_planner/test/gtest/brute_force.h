// Independent collision reference for the tests: the occupied (and optionally unknown) voxels of
// an OcTree looked up key by key, without the distance map.
#pragma once

#include <cmath>
#include <limits>
#include <vector>

#include <octomap/OcTree.h>

#include "orchard_planner/distance_map.h"
#include "orchard_planner/planner.h"

namespace orchard_planner
{
namespace test
{
/// Distance from p to the nearest obstacle voxel's cube, searched up to `reach` (returns
/// +infinity when none is that close). Obstacle: occupied, or unknown when unknown_as_occupied.
inline double bruteDistance(const octomap::OcTree& tree, const Vec3& p, double reach, bool unknown_as_occupied = false)
{
  const double res = tree.getResolution();
  const octomap::OcTreeKey lo = tree.coordToKey(p.x - reach, p.y - reach, p.z - reach);
  const octomap::OcTreeKey hi = tree.coordToKey(p.x + reach, p.y + reach, p.z + reach);
  double best = std::numeric_limits<double>::infinity();
  for (unsigned i = lo[0]; i <= hi[0]; ++i)
    for (unsigned j = lo[1]; j <= hi[1]; ++j)
      for (unsigned k = lo[2]; k <= hi[2]; ++k)
      {
        const octomap::OcTreeKey key(i, j, k);
        const octomap::OcTreeNode* node = tree.search(key);
        const bool obstacle = node ? tree.isNodeOccupied(node) : unknown_as_occupied;
        if (!obstacle)
          continue;
        const octomap::point3d c = tree.keyToCoord(key);
        const double d = pointBoxDistance(p, Vec3{ c.x(), c.y(), c.z() }, res);
        if (d < best)
          best = d;
      }
  return best;
}

/// Every point at most `step` apart along the path is farther than `radius` from every obstacle
/// voxel. *worst gets the smallest distance met (capped at radius + 1 voxel).
inline bool pathClear(const octomap::OcTree& tree, const std::vector<Pose>& path, double radius, double step,
                      double* worst = nullptr, bool unknown_as_occupied = false)
{
  double lowest = std::numeric_limits<double>::infinity();
  const double reach = radius + tree.getResolution();
  for (std::size_t i = 0; i + 1 < path.size() || (i == 0 && path.size() == 1); ++i)
  {
    const Pose& a = path[i];
    const Pose& b = path.size() == 1 ? path[0] : path[i + 1];
    const double len = std::sqrt((b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y) + (b.z - a.z) * (b.z - a.z));
    const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
    for (int k = 0; k <= n; ++k)
    {
      const double t = static_cast<double>(k) / n;
      const Vec3 p{ a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.z + t * (b.z - a.z) };
      lowest = std::min(lowest, bruteDistance(tree, p, reach, unknown_as_occupied));
    }
  }
  if (worst)
    *worst = std::min(lowest, reach);
  return lowest > radius;
}

}  // namespace test
}  // namespace orchard_planner
