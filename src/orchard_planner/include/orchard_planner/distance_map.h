// Clearance of a point against an octomap::OcTree: a Euclidean distance map
// (dynamicEDT3D's DynamicEDTOctomap, shipped with OctoMap) over the planning volume, plus an
// exact voxel test where the distance map alone cannot decide.
//
// What "free" means here: the sphere of radius r around p holds no obstacle voxel, i.e. the
// Euclidean distance from p to the nearest point of every obstacle voxel's cube is > r. Obstacle
// voxels are the occupied ones, and the unknown ones when unknown_as_occupied.
//
// The distance map stores, per voxel, the distance between voxel centres; from it,
// clearance(p) = d(cell of p) - |p - centre of that cell| - sqrt(3)/2 * voxel
// is a lower bound of the true distance from p to the nearest obstacle cube (triangle
// inequality, half diagonal of a cube). isFree(p, r) accepts at once when clearance(p) > r and
// otherwise tests the obstacle voxels whose cubes meet the sphere's bounding box one by one, so
// its answer is exact (for the voxels of the map it was built on).
//
// Memory: DynamicEDTOctomap keeps 28 bytes per voxel of its box. When the box has more than
// max_cells voxels at the map's resolution, the map is first coarsened by 2, 4, ... (a coarse
// voxel is an obstacle when any voxel inside it is one, so the check stays conservative).
// ROS-free.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include <octomap/OcTree.h>

namespace orchard_planner
{
struct Vec3
{
  double x = 0.0, y = 0.0, z = 0.0;
};

/// Axis-aligned box (m, map frame).
struct Box3
{
  Vec3 min, max;
  bool contains(const Vec3& p) const
  {
    return p.x >= min.x && p.x <= max.x && p.y >= min.y && p.y <= max.y && p.z >= min.z && p.z <= max.z;
  }
};

struct DistanceMapOptions
{
  double radius = 0.4;               ///< m: the largest radius isFree() will be asked for
  bool unknown_as_occupied = false;
  std::size_t max_cells = 20000000;  ///< coarsen the map above this many voxels in the box
};

class DistanceMap
{
public:
  DistanceMap();
  ~DistanceMap();
  DistanceMap(const DistanceMap&) = delete;
  DistanceMap& operator=(const DistanceMap&) = delete;

  /// Builds the distance map for queries inside `query_box` (the planner's state bounds). The map
  /// covers query_box grown by radius + one voxel, so that every obstacle that matters is in it.
  /// Returns "" or the reason it could not be built (empty tree, bad box, ...).
  std::string build(const octomap::OcTree& tree, const Box3& query_box, const DistanceMapOptions& options);

  bool ready() const { return static_cast<bool>(edt_); }

  /// Lower bound of the distance (m) from p to the nearest obstacle voxel's cube, at most
  /// maxDistance(); -infinity outside the distance map's box (the query box grown by radius + voxel).
  double clearance(const Vec3& p) const;

  /// True when no obstacle voxel's cube comes within r of p (exact on this map's voxels);
  /// false outside the query box given to build(). r must be <= options.radius given to build().
  bool isFree(const Vec3& p, double r) const;

  /// Distance (m) from p to the nearest obstacle voxel's cube: exact when it is below `reach`,
  /// else a lower bound >= reach; -infinity outside the query box. reach must be <= options.radius + one voxel.
  double distanceWithin(const Vec3& p, double reach) const;

  /// Distances are clamped here (m): clearance() never exceeds it.
  double maxDistance() const { return max_distance_; }
  /// Voxel size of the map the distance map was built on (m).
  double resolution() const { return resolution_; }
  /// Voxel size of the input map (m).
  double mapResolution() const { return map_resolution_; }
  /// 0: built at the map's resolution; k: on a 2^k coarser copy.
  int coarsening() const { return coarsening_; }
  std::size_t cells() const { return cells_; }
  double buildSeconds() const { return build_seconds_; }
  const Box3& box() const { return box_; }

private:
  /// Smallest distance from p to an obstacle cube meeting the sphere of radius r (+infinity when
  /// none); with stop_at_first, the first one found within r.
  double nearestWithin(const Vec3& p, double r, bool stop_at_first) const;

  struct Impl;
  std::unique_ptr<octomap::OcTree> tree_;  // the (possibly coarsened) tree the EDT refers to
  std::unique_ptr<Impl> edt_;
  double max_distance_ = 0.0, resolution_ = 0.0, map_resolution_ = 0.0, build_seconds_ = 0.0;
  double half_diagonal_ = 0.0;
  int coarsening_ = 0;
  std::size_t cells_ = 0;
  Box3 box_, query_box_;
  octomap::OcTreeKey key_min_, key_max_;
};

/// A copy of `tree` with voxels 2^levels times larger: a coarse voxel is occupied when any voxel
/// inside it is occupied, else free when some voxel inside it is known free (when
/// unknown_as_occupied: when every voxel inside it is known free, else occupied), else unknown.
/// Exposed for tests.
std::unique_ptr<octomap::OcTree> coarsenTree(const octomap::OcTree& tree, int levels, bool unknown_as_occupied);

/// Distance (m) from p to the cube of edge `size` centred at c.
double pointBoxDistance(const Vec3& p, const Vec3& c, double size);

}  // namespace orchard_planner
