// Tree and row localisation from the occupied voxel centres of the map (the paper's section 4.3)
// and the waypoints that follow from it (figure 5).
//
// Pipeline: remove the ground by a height threshold; project the rest onto the ground plane;
// cluster by Euclidean distance (0.2 m); split a cluster that holds several crown tops (crowns of
// neighbouring trees that touch); take each tree's centre; estimate the row direction from the
// tree centres (nearest-neighbour directions, then the pooled within-row principal axis: no
// assumption that rows follow the map axes, nor that the orchard is longer along its rows);
// group the trees into rows by their distance across that direction.
//
// Centre of a tree (centre_method):
//  * "bbox": centre of the cluster's bounding box, the paper's definition;
//  * "top":  centroid of the columns whose highest voxel is within top_band of the crown's highest
//            voxel and which connect to it: the middle of the crown top (the leader tip);
//  * "stem": centroid of the trunk voxels under the crown (needs the trunk in the map: a view from
//            the side, e.g. the lane pass; a view from the scouting altitude does not reach it);
//  * "auto": stem where the trunk is mapped, else top.
// The crowns of the simulated trees are not symmetric about their stems, so "bbox" is 0.1-0.2 m
// off; see README.md for the measured figures.
//
// ROS-free: plain structs in and out, errors returned as text.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "orchard_mapping/map_queries.h"

namespace orchard_mapping
{
struct LocalisationConfig
{
  // Ground removal (sec. 4.3: "the ground points are removed using a threshold").
  double ground_z = 0.0;          ///< m, ground height in the map frame
  double ground_threshold = 0.6;  ///< m above ground_z, (0, 10]: voxels below are ground, vegetation, trunks
  // Clustering of the projected points (sec. 4.3: 0.2 m).
  double cluster_tolerance = 0.2;      ///< m, (0, 10]
  std::size_t min_cluster_voxels = 30;  ///< smaller clusters are noise, [1, 1e9]
  double min_tree_height = 1.0;        ///< m above ground_z, [0, 100]: lower clusters are not trees
  double min_tree_separation = 1.0;    ///< m, (0, 100]: crown tops closer than this are one tree
  double top_local_radius = 0.3;       ///< m, (0, 10]: a crown top is the highest column this close
  // Centre of a tree.
  std::string centre_method = "auto";  ///< bbox (paper) | top | stem | auto
  double top_band = 0.1;               ///< m, (0, 10]: columns reaching this close to the highest voxel form the top
  double top_radius = 1.0;             ///< m, (0, 10]: ... when this close to the highest column
  double stem_min_z = 0.05;            ///< m above ground_z: trunk band bottom (above the ground voxels)
  double stem_max_z = 0.9;             ///< m above ground_z: trunk band top (first scaffolds)
  double stem_search_radius = 0.4;     ///< m, (0, 10]: trunk searched this close to the crown estimate
  double stem_min_height = 0.5;        ///< m, (0, 10]: vertical extent of voxels a trunk column must span
  double stem_base_max_z = 0.35;       ///< m above ground_z, (stem_min_z, stem_max_z]: ... reaching below this
                                       ///< (from the scouting altitude nothing below ~0.45 m is in range)
  double stem_radius = 0.1;            ///< m, (0, 1]: trunk voxels averaged in this disc (mean shift)
  // Rows (sec. 4.3: rows are farther apart than neighbouring trees).
  double row_tolerance = 1.0;  ///< m, (0, 100]: trees within this distance across the rows share a row

  std::string validate() const;
};

/// One tree found in the map.
struct MapTree
{
  std::uint32_t id = 0;      ///< row by row, along the row direction
  int row = -1;
  double x = 0.0, y = 0.0;   ///< centre by centre_method (m, map)
  double height = 0.0;       ///< ground_z to the top of the highest voxel (m)
  double crown_width = 0.0;  ///< twice the farthest horizontal reach of its voxels from the centre (m)
  std::size_t voxels = 0;    ///< crown voxels in its cluster
  std::string centre_source; ///< "bbox", "top" or "stem"
  double bbox_x = 0.0, bbox_y = 0.0;  ///< paper's centre (bounding box)
  double top_x = 0.0, top_y = 0.0;    ///< crown top centre
  bool has_stem = false;
  double stem_x = 0.0, stem_y = 0.0;  ///< trunk centre when has_stem
  std::size_t stem_levels = 0;        ///< voxel heights of the best trunk column
};

struct TreeRow
{
  int id = 0;
  double across = 0.0;  ///< mean coordinate across the rows (m, along (-sin a, cos a))
  double along_min = 0.0, along_max = 0.0;  ///< extent of its tree centres along the rows (m)
  std::vector<std::size_t> trees;  ///< indices into Localisation::trees, along the row
};

struct Localisation
{
  std::vector<MapTree> trees;
  std::vector<TreeRow> rows;
  double row_direction = 0.0;  ///< a: rows run along (cos a, sin a), a in (-pi/2, pi/2]
  std::size_t input_voxels = 0, crown_voxels = 0;
  std::size_t clusters = 0, rejected_clusters = 0, split_clusters = 0;
};

/// Finds trees and rows in the occupied voxel centres (resolution: the map's voxel size).
std::string localiseTrees(const std::vector<Point3>& centers, double resolution, const LocalisationConfig& config,
                          Localisation* out);

/// Row direction and row membership of points in the plane (tree centres). direction in
/// (-pi/2, pi/2]; row_of[i] = row index of point i, rows ordered across, 0 = smallest across.
/// Exposed for tests; localiseTrees calls it.
void estimateRows(const std::vector<double>& x, const std::vector<double>& y, double row_tolerance,
                  double* direction, std::vector<int>* row_of);

// ---- waypoints -----------------------------------------------------------------------------
struct Pose4
{
  double x = 0.0, y = 0.0, z = 0.0, yaw = 0.0;  ///< m, rad; camera pitch 0 (horizontal)
};

/// Data-collection poses (paper figure 5): one per tree, in the lane beside its row.
struct CollectionConfig
{
  double hfov_deg = 87.0;        ///< camera horizontal FoV (deg, (0, 180)); D435i depth
  double vfov_deg = 58.0;        ///< camera vertical FoV (deg, (0, 180))
  double max_range = 3.0;        ///< m, (0, 100]: depth range (sec. 9)
  double range_margin = 0.2;     ///< m, [0, max_range): keep the tree axis this much inside the range
  double fov_margin_deg = 2.0;   ///< deg, [0, 30]: keep the tree this far inside the FoV edges
  double drone_radius = 0.3;     ///< m, [0, 10]: collision sphere
  double clearance = 0.2;        ///< m, [0, 10]: extra distance kept from any crown
  double min_altitude = 0.5;     ///< m above ground_z, [0, 100]
  double altitude = 0.0;         ///< m above ground_z; <= 0: half of each tree's height (centres it)
  double ground_z = 0.0;         ///< m
  double default_row_spacing = 4.0;  ///< m, (0, 100]: lane width assumed with a single row
  /// Where the camera sits on the drone: the pose placed is the drone's (base_link, what
  /// /drone/fly_to flies), with the camera (camera_link) camera_mount_x ahead of it and
  /// camera_mount_z above it; the FoV and range hold for the camera, the clearances for the body.
  double camera_mount_x = 0.0;   ///< m, [-1, 1]
  double camera_mount_z = 0.0;   ///< m, [-1, 1]

  std::string validate() const;
};

struct CollectionWaypoint
{
  Pose4 pose;               ///< the drone's (base_link) pose; the camera is mounted on it
  std::uint32_t tree_id = 0;
  int row = -1;
  int side = 1;             ///< +1: viewed from the lane at larger across, -1: smaller
  double stand_off = 0.0;   ///< horizontal distance from the camera to the tree centre (m)
  bool fits = true;         ///< whole tree inside the FoV with its axis inside the range
};

/// One pose per tree, rows 2k and 2k+1 viewed from the lane between them, ordered lane by lane,
/// alternating the direction along the lanes.
std::string collectionWaypoints(const Localisation& loc, const CollectionConfig& config,
                                std::vector<CollectionWaypoint>* out);

/// Lane pass: fly the middle of every lane with the camera horizontal facing a row, each row
/// from both sides, so that the trunks enter the map (the stem centres of "auto" / "stem").
struct LanePassConfig
{
  double altitude = 1.0;        ///< m above ground_z, (0, 100]: above lane vegetation plus the drone radius
  double extension = 1.5;       ///< m, [0, 100]: lanes extend this far beyond the outermost trees
  double ground_z = 0.0;        ///< m
  double default_row_spacing = 4.0;  ///< m, (0, 100]: lane width assumed with a single row

  std::string validate() const;
};

/// Waypoints in flying order: each pass is two poses (start, end) facing the row it maps.
std::string lanePassWaypoints(const Localisation& loc, const LanePassConfig& config, std::vector<Pose4>* out);

}  // namespace orchard_mapping
