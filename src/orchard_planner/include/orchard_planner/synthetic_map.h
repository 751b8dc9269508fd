// Synthetic OctoMaps for tests, the benchmark and the rostest: boxes, cylinders, ellipsoids, and
// an orchard-like map (rows of trunks with ellipsoid crowns on a ground plane) with the
// data-collection waypoints of the paper's figure 5 (one per tree, in the lane beside its row,
// at half the tree's height, facing it). ROS-free, deterministic for a given seed.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <octomap/OcTree.h>

#include "orchard_planner/tour.h"

namespace orchard_planner
{
/// Marks every voxel whose centre is inside the shape occupied (or free with occupied = false).
void addBox(octomap::OcTree* tree, const Vec3& min, const Vec3& max, bool occupied = true);
void addCylinder(octomap::OcTree* tree, double cx, double cy, double radius, double z_min, double z_max,
                 bool occupied = true);
void addEllipsoid(octomap::OcTree* tree, const Vec3& centre, double radius_xy, double radius_z, bool occupied = true);

struct OrchardSpec
{
  int rows = 3;
  int trees_per_row = 5;
  double row_spacing = 4.0;     ///< m between row centre lines
  double tree_spacing = 1.5;    ///< m between trees along a row
  double row_angle_deg = 0.0;   ///< rows run along (cos a, sin a)
  double height_min = 1.5, height_max = 3.0;   ///< m, tree height (uniform)
  double crown_width_min = 1.0, crown_width_max = 1.6;  ///< m
  double crown_base = 0.6;      ///< m, bottom of the crown above ground
  double trunk_radius = 0.06;   ///< m
  double ground_margin = 3.0;   ///< m of ground plane around the outermost trees
  double resolution = 0.05;     ///< m, voxel size
  bool free_space = false;      ///< also mark the air between ground and max height + 0.5 m free
  std::uint32_t seed = 1;
};

struct SyntheticTree
{
  int id = 0, row = 0;
  double x = 0.0, y = 0.0, height = 0.0, crown_width = 0.0;
};

struct Orchard
{
  std::unique_ptr<octomap::OcTree> tree;
  std::vector<SyntheticTree> trees;
  /// One per tree, lane index = the lane beside its row (rows 2k and 2k+1 share lane k; a last
  /// even row is seen from its outer lane), at the lane's centre line.
  std::vector<TourWaypoint> collection;
  Pose home;  ///< a free pose before the first row, at 1.5 m
};

Orchard makeOrchard(const OrchardSpec& spec);

}  // namespace orchard_planner
