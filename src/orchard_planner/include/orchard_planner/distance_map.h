// Clearance of a point against an octomap::OcTree: a Euclidean distance map over the planning
// volume (a dense grid of the distance to the nearest obstacle voxel, computed by an exact
// separable distance transform), plus an exact voxel test where the distance map alone cannot
// decide.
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
// Rebuilds: build() first rasterises the obstacle voxels into a bit set; when that set, the box
// and the resolution equal the previous build's, the distance transform is kept (a republished or
// unchanged map costs the rasterisation only).
//
// Memory: 4 bytes (distance) + 1 bit (obstacle) per voxel of the box. When the box has more than
// max_cells voxels at the map's resolution, the map is first coarsened by 2, 4, ... (a coarse
// voxel is an obstacle when any voxel inside it is one, so the check stays conservative).
// ROS-free.
#pragma once

#include <cmath>
#include <cstddef>
#include <memory>
#include <cstdint>
#include <string>
#include <vector>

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
  bool operator==(const Box3& o) const
  {
    return min.x == o.min.x && min.y == o.min.y && min.z == o.min.z && max.x == o.max.x && max.y == o.max.y &&
           max.z == o.max.z;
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

  bool ready() const { return !distance_.empty(); }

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
  std::size_t cells() const { return distance_.size(); }
  /// Wall time of the last build() (s), rasterisation included.
  double buildSeconds() const { return build_seconds_; }
  /// True when the last build() found the same obstacles, box and resolution as the one before
  /// and kept its distance transform.
  bool lastBuildReused() const { return reused_; }
  /// Counts the distance transforms computed (a kept one does not count): callers that derive
  /// data from the distance map (the planner's clearance grid) rebuild it when this changes.
  std::uint64_t revision() const { return revision_; }
  const Box3& box() const { return box_; }

private:
  /// Smallest distance from p to an obstacle cube meeting the sphere of radius r (+infinity when
  /// none); with stop_at_first, the first one found within r.
  double nearestWithin(const Vec3& p, double r, bool stop_at_first) const;
  /// Cell index along one axis (may be outside [0, n)).
  int cellOf(double v, int axis) const { return static_cast<int>(std::floor((v - origin_[axis]) / resolution_)); }
  double cellCentre(int i, int axis) const { return origin_[axis] + (i + 0.5) * resolution_; }
  std::size_t index(int i, int j, int k) const
  {
    return (static_cast<std::size_t>(k) * size_[1] + static_cast<std::size_t>(j)) * size_[0] + static_cast<std::size_t>(i);
  }
  bool isObstacle(std::size_t cell) const { return (obstacles_[cell >> 6] >> (cell & 63)) & 1u; }
  /// Drops the distance map; returns why.
  std::string clear(const std::string& why);
  void rasterise(const octomap::OcTree& tree, bool unknown_as_occupied, std::vector<std::uint64_t>* bits) const;
  void transform();

  std::vector<float> distance_;            // m, centre to nearest obstacle centre, capped at max_distance_
  std::vector<std::uint64_t> obstacles_;   // one bit per cell, x fastest
  double max_distance_ = 0.0, resolution_ = 0.0, map_resolution_ = 0.0, build_seconds_ = 0.0;
  double half_diagonal_ = 0.0;
  int coarsening_ = 0;
  bool unknown_as_occupied_ = false, reused_ = false;
  std::uint64_t revision_ = 0;
  int size_[3] = { 0, 0, 0 };
  double origin_[3] = { 0.0, 0.0, 0.0 };  // m, the min corner of cell (0, 0, 0)
  Box3 box_, query_box_;
};

/// A copy of `tree` with voxels 2^levels times larger: a coarse voxel is occupied when any voxel
/// inside it is occupied, else free when some voxel inside it is known free (when
/// unknown_as_occupied: when every voxel inside it is known free, else occupied), else unknown.
/// Exposed for tests.
std::unique_ptr<octomap::OcTree> coarsenTree(const octomap::OcTree& tree, int levels, bool unknown_as_occupied);

/// Distance (m) from p to the cube of edge `size` centred at c.
double pointBoxDistance(const Vec3& p, const Vec3& c, double size);

}  // namespace orchard_planner
