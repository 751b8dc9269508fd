// What the mapping nodelet publishes, computed from an octomap::OcTree without ROS:
// occupied voxel centres (the paper's "downsampled point cloud", sec. 4.2), a 2D projection
// (octomap_server's /projected_map), octomap_server's height colour map, and box clearing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <octomap/OcTree.h>

namespace orchard_mapping
{
struct Point3
{
  double x = 0.0, y = 0.0, z = 0.0;
};

/// Which occupied voxels count (octomap_server's occupancy_min_z / max_z, filter_speckles).
struct CenterOptions
{
  double min_z = -std::numeric_limits<double>::max();  ///< m, map frame
  double max_z = std::numeric_limits<double>::max();
  bool filter_speckles = false;  ///< drop full-depth occupied voxels with no occupied 26-neighbour
  bool at_resolution = true;     ///< a pruned (coarser) occupied leaf gives all its voxel centres
  /// Most centres returned (24 bytes each): a pruned leaf near the root stands for up to 2^45.
  std::size_t max_centers = kMaxCenters;
  static constexpr std::size_t kMaxCenters = 50000000;  // 1.2 GB; a 10 x 30 tree orchard has 0.74 M
};

/// A voxel with no occupied voxel among its 26 neighbours (octomap_server's isSpeckleNode).
bool isSpeckle(const octomap::OcTree& tree, const octomap::OcTreeKey& key);

/// Centres of the occupied leaves; with at_resolution, pruned leaves are split into the centres
/// of the full-resolution voxels they stand for. Throws std::length_error, naming the leaf, before
/// it would return more than options.max_centers.
std::vector<Point3> occupiedCenters(const octomap::OcTree& tree, const CenterOptions& options);

/// A 2D occupancy grid (nav_msgs/OccupancyGrid's data layout: row-major from (origin_x, origin_y),
/// -1 unknown, 0 free, 100 occupied).
struct ProjectedGrid
{
  double origin_x = 0.0, origin_y = 0.0, resolution = 0.0;
  unsigned width = 0, height = 0;
  std::vector<std::int8_t> data;
};

/// octomap_server's projection: every leaf with its centre in [min_z, max_z] marks the cells
/// under it, occupied overriding free. Empty grid for an empty tree.
ProjectedGrid projectMap(const octomap::OcTree& tree, double min_z, double max_z);

/// octomap_server's heightMapColor: HSV hue h in [0, 1) to RGB in [0, 1].
void heightColor(double h, double* r, double* g, double* b);

/// Marks every leaf that intersects the box as free at the clamping minimum (octomap_server's
/// clear_bbx service). Returns the number of leaves changed.
std::size_t clearBox(octomap::OcTree& tree, const octomap::point3d& min, const octomap::point3d& max);

}  // namespace orchard_mapping
