#include "orchard_planner/distance_map.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include <dynamicEDT3D/dynamicEDTOctomap.h>

namespace orchard_planner
{
struct DistanceMap::Impl
{
  Impl(float max_distance, octomap::OcTree* tree, const octomap::point3d& min, const octomap::point3d& max,
       bool unknown_as_occupied)
    : edt(max_distance, tree, min, max, unknown_as_occupied)
  {
  }
  DynamicEDTOctomap edt;
};

DistanceMap::DistanceMap() = default;
DistanceMap::~DistanceMap() = default;

double pointBoxDistance(const Vec3& p, const Vec3& c, double size)
{
  const double h = 0.5 * size;
  const double dx = std::max(std::fabs(p.x - c.x) - h, 0.0);
  const double dy = std::max(std::fabs(p.y - c.y) - h, 0.0);
  const double dz = std::max(std::fabs(p.z - c.z) - h, 0.0);
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

namespace
{
struct SubtreeState
{
  bool occupied = false;  // some voxel inside is occupied
  bool free = false;      // some voxel inside is known free
  bool complete = true;   // every voxel inside is known
};

SubtreeState classify(const octomap::OcTree& tree, const octomap::OcTreeNode* node)
{
  SubtreeState s;
  if (!tree.nodeHasChildren(node))
  {
    s.occupied = tree.isNodeOccupied(node);
    s.free = !s.occupied;
    return s;
  }
  for (unsigned i = 0; i < 8; ++i)
  {
    if (!tree.nodeChildExists(node, i))
    {
      s.complete = false;
      continue;
    }
    const SubtreeState c = classify(tree, tree.getNodeChild(node, i));
    s.occupied = s.occupied || c.occupied;
    s.free = s.free || c.free;
    s.complete = s.complete && c.complete;
  }
  return s;
}

std::size_t cellsFor(const Box3& box, double res)
{
  const double nx = std::floor((box.max.x - box.min.x) / res) + 2.0;
  const double ny = std::floor((box.max.y - box.min.y) / res) + 2.0;
  const double nz = std::floor((box.max.z - box.min.z) / res) + 2.0;
  const double n = nx * ny * nz;
  return n > 4e18 ? std::numeric_limits<std::size_t>::max() : static_cast<std::size_t>(n);
}
}  // namespace

std::unique_ptr<octomap::OcTree> coarsenTree(const octomap::OcTree& tree, int levels, bool unknown_as_occupied)
{
  if (levels <= 0)
    return std::unique_ptr<octomap::OcTree>(new octomap::OcTree(tree));
  const unsigned depth = tree.getTreeDepth();
  levels = std::min<int>(levels, static_cast<int>(depth) - 1);
  const unsigned max_depth = depth - static_cast<unsigned>(levels);
  const double coarse_res = tree.getResolution() * static_cast<double>(1u << levels);
  std::unique_ptr<octomap::OcTree> coarse(new octomap::OcTree(coarse_res));
  coarse->setOccupancyThres(tree.getOccupancyThres());
  const float occupied = coarse->getClampingThresMaxLog(), free = coarse->getClampingThresMinLog();
  if (tree.getRoot() == nullptr)
    return coarse;
  for (auto it = tree.begin_tree(max_depth), end = tree.end_tree(); it != end; ++it)
  {
    // Nodes at max_depth, and real leaves above it (pruned, larger than a coarse voxel).
    if (it.getDepth() < max_depth && tree.nodeHasChildren(&(*it)))
      continue;
    const SubtreeState s = classify(tree, &(*it));
    float value;
    if (s.occupied)
      value = occupied;
    else if (unknown_as_occupied)
      value = (s.complete && s.free) ? free : occupied;
    else if (s.free)
      value = free;
    else
      continue;
    const double size = it.getSize();
    const int n = std::max(1, static_cast<int>(std::lround(size / coarse_res)));
    const octomap::point3d c = it.getCoordinate();
    const double x0 = c.x() - 0.5 * size, y0 = c.y() - 0.5 * size, z0 = c.z() - 0.5 * size;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k)
          coarse->setNodeValue(octomap::point3d(static_cast<float>(x0 + (i + 0.5) * coarse_res),
                                                static_cast<float>(y0 + (j + 0.5) * coarse_res),
                                                static_cast<float>(z0 + (k + 0.5) * coarse_res)),
                               value, true);
  }
  coarse->updateInnerOccupancy();
  return coarse;
}

std::string DistanceMap::build(const octomap::OcTree& tree, const Box3& query_box, const DistanceMapOptions& options)
{
  const auto t0 = std::chrono::steady_clock::now();
  edt_.reset();
  tree_.reset();
  if (!(options.radius >= 0.0) || !std::isfinite(options.radius))
    return "distance map radius must be finite and >= 0";
  if (!(query_box.max.x > query_box.min.x && query_box.max.y > query_box.min.y && query_box.max.z > query_box.min.z))
    return "empty planning volume";
  if (tree.size() == 0)
    return "the map is empty";
  map_resolution_ = tree.getResolution();

  // Smallest coarsening whose box fits in max_cells.
  int levels = 0;
  double res = map_resolution_;
  Box3 box;
  for (;; ++levels, res *= 2.0)
  {
    const double grow = options.radius + res;
    box = query_box;
    box.min.x -= grow, box.min.y -= grow, box.min.z -= grow;
    box.max.x += grow, box.max.y += grow, box.max.z += grow;
    if (cellsFor(box, res) <= options.max_cells)
      break;
    if (levels >= 8)
    {
      std::ostringstream s;
      s << "the planning volume needs more than " << options.max_cells
        << " distance map cells even at 256x the voxel size";
      return s.str();
    }
  }
  tree_ = coarsenTree(tree, levels, options.unknown_as_occupied);
  coarsening_ = levels;
  resolution_ = tree_->getResolution();
  half_diagonal_ = 0.5 * std::sqrt(3.0) * resolution_;
  max_distance_ = options.radius + 3.0 * resolution_;
  box_ = box;
  query_box_ = query_box;
  const octomap::point3d min(static_cast<float>(box.min.x), static_cast<float>(box.min.y),
                             static_cast<float>(box.min.z));
  const octomap::point3d max(static_cast<float>(box.max.x), static_cast<float>(box.max.y),
                             static_cast<float>(box.max.z));
  if (!tree_->coordToKeyChecked(min, key_min_) || !tree_->coordToKeyChecked(max, key_max_))
  {
    tree_.reset();
    return "the planning volume is outside the octree's coordinate range";
  }
  cells_ = static_cast<std::size_t>(key_max_[0] - key_min_[0] + 1) * (key_max_[1] - key_min_[1] + 1) *
           (key_max_[2] - key_min_[2] + 1);
  edt_.reset(new Impl(static_cast<float>(max_distance_), tree_.get(), min, max, options.unknown_as_occupied));
  edt_->edt.update(true);
  build_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return "";
}

double DistanceMap::clearance(const Vec3& p) const
{
  if (!edt_ || !box_.contains(p))
    return -std::numeric_limits<double>::infinity();
  const octomap::OcTreeKey key = tree_->coordToKey(p.x, p.y, p.z);
  if (key[0] < key_min_[0] || key[1] < key_min_[1] || key[2] < key_min_[2] || key[0] > key_max_[0] ||
      key[1] > key_max_[1] || key[2] > key_max_[2])
    return -std::numeric_limits<double>::infinity();
  const double d = edt_->edt.getDistance_unsafe(key);
  const octomap::point3d c = tree_->keyToCoord(key);
  const double ex = p.x - c.x(), ey = p.y - c.y(), ez = p.z - c.z();
  return d - std::sqrt(ex * ex + ey * ey + ez * ez) - half_diagonal_;
}

bool DistanceMap::isFree(const Vec3& p, double r) const
{
  if (!edt_ || !query_box_.contains(p))
    return false;
  if (clearance(p) > r)
    return true;
  return nearestWithin(p, r, true) > r;
}

double DistanceMap::distanceWithin(const Vec3& p, double reach) const
{
  if (!edt_ || !query_box_.contains(p))
    return -std::numeric_limits<double>::infinity();
  const double bound = clearance(p);
  if (bound >= reach)
    return bound;
  return std::min(nearestWithin(p, reach, false), reach);
}

double DistanceMap::nearestWithin(const Vec3& p, double r, bool stop_at_first) const
{
  // Every obstacle voxel whose cube meets the sphere, slice by slice (the cells whose cubes meet
  // the sphere's chord in x, then y, then z). The distance map's box covers the query box grown
  // by the largest radius + one voxel, so none is missed.
  const double h = 0.5 * resolution_, obstacle = 0.5 * resolution_;
  double nearest = std::numeric_limits<double>::infinity();
  const int i0 = std::max<int>(tree_->coordToKey(p.x - r), key_min_[0]);
  const int i1 = std::min<int>(tree_->coordToKey(p.x + r), key_max_[0]);
  for (int i = i0; i <= i1; ++i)
  {
    octomap::OcTreeKey key(static_cast<octomap::key_type>(i), 0, 0);
    const double dx = std::max(std::fabs(p.x - tree_->keyToCoord(key[0])) - h, 0.0);
    const double rest_x = r * r - dx * dx;
    if (rest_x < 0.0)
      continue;
    const double ry = std::sqrt(rest_x);
    const int j0 = std::max<int>(tree_->coordToKey(p.y - ry), key_min_[1]);
    const int j1 = std::min<int>(tree_->coordToKey(p.y + ry), key_max_[1]);
    for (int j = j0; j <= j1; ++j)
    {
      key[1] = static_cast<octomap::key_type>(j);
      const double dy = std::max(std::fabs(p.y - tree_->keyToCoord(key[1])) - h, 0.0);
      const double rest_y = rest_x - dy * dy;
      if (rest_y < 0.0)
        continue;
      const double rz = std::sqrt(rest_y);
      const int k0 = std::max<int>(tree_->coordToKey(p.z - rz), key_min_[2]);
      const int k1 = std::min<int>(tree_->coordToKey(p.z + rz), key_max_[2]);
      for (int k = k0; k <= k1; ++k)
      {
        key[2] = static_cast<octomap::key_type>(k);
        if (edt_->edt.getDistance_unsafe(key) >= obstacle)
          continue;
        const double dz = std::max(std::fabs(p.z - tree_->keyToCoord(key[2])) - h, 0.0);
        const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (d < nearest)
          nearest = d;
        if (stop_at_first && d <= r)
          return d;
      }
    }
  }
  return nearest;
}

}  // namespace orchard_planner
