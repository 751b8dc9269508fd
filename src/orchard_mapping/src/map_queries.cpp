#include "orchard_mapping/map_queries.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace orchard_mapping
{
bool isSpeckle(const octomap::OcTree& tree, const octomap::OcTreeKey& key)
{
  octomap::OcTreeKey k;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
      {
        if (dx == 0 && dy == 0 && dz == 0)
          continue;
        k[0] = static_cast<octomap::key_type>(key[0] + dx);
        k[1] = static_cast<octomap::key_type>(key[1] + dy);
        k[2] = static_cast<octomap::key_type>(key[2] + dz);
        const octomap::OcTreeNode* node = tree.search(k);
        if (node && tree.isNodeOccupied(node))
          return false;
      }
  return true;
}

namespace
{
// How many of a pruned leaf's n layers of voxels have their centre within [min_z, max_z].
std::size_t layersWithin(double z0, double res, int n, const CenterOptions& options)
{
  std::size_t layers = 0;
  for (int k = 0; k < n; ++k)
    if (z0 + k * res >= options.min_z && z0 + k * res <= options.max_z)
      ++layers;
  return layers;
}

void refuseOverBudget(std::size_t have, std::size_t layers, int n, double x, double y, double z, double size,
                      std::size_t max_centers)
{
  const double more = static_cast<double>(layers) * n * n;
  if (static_cast<double>(have) + more <= static_cast<double>(max_centers))
    return;
  std::ostringstream s;
  s << "the map's occupied voxels exceed " << max_centers << " centres: a pruned occupied leaf " << size
    << " m a side at (" << x << ", " << y << ", " << z << ") alone stands for " << more << " voxels";
  throw std::length_error(s.str());
}
}  // namespace

std::vector<Point3> occupiedCenters(const octomap::OcTree& tree, const CenterOptions& options)
{
  std::vector<Point3> out;
  const unsigned max_depth = tree.getTreeDepth();
  const double res = tree.getResolution();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it)
  {
    if (!tree.isNodeOccupied(*it))
      continue;
    const unsigned depth = it.getDepth();
    if (depth == max_depth || !options.at_resolution)
    {
      const double z = it.getZ();
      if (z < options.min_z || z > options.max_z)
        continue;
      if (options.filter_speckles && depth == max_depth && isSpeckle(tree, it.getKey()))
        continue;
      out.push_back(Point3{ it.getX(), it.getY(), z });
      continue;
    }
    // A pruned occupied leaf: the centres of the voxels it covers.
    const int n = 1 << (max_depth - depth);
    const double half = 0.5 * it.getSize();
    const double x0 = it.getX() - half + 0.5 * res, y0 = it.getY() - half + 0.5 * res,
                 z0 = it.getZ() - half + 0.5 * res;
    refuseOverBudget(out.size(), layersWithin(z0, res, n, options), n, it.getX(), it.getY(), it.getZ(),
                     it.getSize(), options.max_centers);
    for (int k = 0; k < n; ++k)
    {
      const double z = z0 + k * res;
      if (z < options.min_z || z > options.max_z)
        continue;
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
          out.push_back(Point3{ x0 + i * res, y0 + j * res, z });
    }
  }
  return out;
}

ProjectedGrid projectMap(const octomap::OcTree& tree, double min_z, double max_z)
{
  ProjectedGrid grid;
  grid.resolution = tree.getResolution();
  if (tree.size() == 0)
    return grid;
  double minx, miny, minz, maxx, maxy, maxz;
  tree.getMetricMin(minx, miny, minz);
  tree.getMetricMax(maxx, maxy, maxz);
  octomap::OcTreeKey kmin, kmax;
  if (!tree.coordToKeyChecked(octomap::point3d(minx, miny, minz), kmin) ||
      !tree.coordToKeyChecked(octomap::point3d(maxx, maxy, maxz), kmax))
    return grid;
  // getMetricMax is the upper border of the last voxel: step back into it.
  kmax[0] = static_cast<octomap::key_type>(std::max<int>(kmin[0], kmax[0] - 1));
  kmax[1] = static_cast<octomap::key_type>(std::max<int>(kmin[1], kmax[1] - 1));
  grid.width = static_cast<unsigned>(kmax[0] - kmin[0] + 1);
  grid.height = static_cast<unsigned>(kmax[1] - kmin[1] + 1);
  const octomap::point3d corner = tree.keyToCoord(kmin);
  grid.origin_x = corner.x() - 0.5 * grid.resolution;
  grid.origin_y = corner.y() - 0.5 * grid.resolution;
  grid.data.assign(static_cast<std::size_t>(grid.width) * grid.height, -1);
  const unsigned max_depth = tree.getTreeDepth();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it)
  {
    const double z = it.getZ();
    if (z < min_z || z > max_z)
      continue;
    const bool occupied = tree.isNodeOccupied(*it);
    const int n = 1 << (max_depth - it.getDepth());
    const octomap::OcTreeKey base = it.getIndexKey();
    for (int dy = 0; dy < n; ++dy)
    {
      const int j = base[1] + dy - kmin[1];
      if (j < 0 || j >= static_cast<int>(grid.height))
        continue;
      for (int dx = 0; dx < n; ++dx)
      {
        const int i = base[0] + dx - kmin[0];
        if (i < 0 || i >= static_cast<int>(grid.width))
          continue;
        std::int8_t& cell = grid.data[static_cast<std::size_t>(j) * grid.width + i];
        if (occupied)
          cell = 100;
        else if (cell == -1)
          cell = 0;
      }
    }
  }
  return grid;
}

void heightColor(double h, double* r, double* g, double* b)
{
  const double s = 1.0, v = 1.0;
  h -= std::floor(h);
  h *= 6.0;
  const int i = static_cast<int>(std::floor(h));
  double f = h - i;
  if (!(i & 1))
    f = 1.0 - f;
  const double m = v * (1.0 - s), n = v * (1.0 - s * f);
  switch (i)
  {
    case 6:
    case 0: *r = v; *g = n; *b = m; break;
    case 1: *r = n; *g = v; *b = m; break;
    case 2: *r = m; *g = v; *b = n; break;
    case 3: *r = m; *g = n; *b = v; break;
    case 4: *r = n; *g = m; *b = v; break;
    case 5: *r = v; *g = m; *b = n; break;
    default: *r = 1.0; *g = 0.5; *b = 0.5; break;
  }
}

std::size_t clearBox(octomap::OcTree& tree, const octomap::point3d& min, const octomap::point3d& max)
{
  std::size_t changed = 0;
  const float free_log = tree.getClampingThresMinLog();
  for (auto it = tree.begin_leafs_bbx(min, max), end = tree.end_leafs_bbx(); it != end; ++it)
  {
    it->setLogOdds(free_log);
    ++changed;
  }
  if (changed)
    tree.updateInnerOccupancy();
  return changed;
}

}  // namespace orchard_mapping
