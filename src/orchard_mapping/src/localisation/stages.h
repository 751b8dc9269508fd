// Private to the localisation sources: the stages localiseTrees runs, in order (the paper's
// section 4.3), each with plain inputs and outputs so that the gtests can run one alone.
//
//   trunkBand      the trunk band's voxel levels and the masks a trunk column must fill
//   buildColumns   ground removal: crown columns (above the threshold) and trunk-band columns
//   clusterColumns Euclidean clustering of the crown columns projected onto the ground plane
//   splitCrowns    small and low clusters rejected; a cluster holding several crown tops split
//   measureTrees   per tree: bounding-box, top and stem centres, height, crown width
//   orderByRows    row direction, rows, and the ids row by row along the rows
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

#include "orchard_mapping/tree_localisation.h"

namespace orchard_mapping
{
namespace localisation
{
// One column of crown voxels (a cell of the ground plane at the map resolution).
struct Column
{
  double x = 0.0, y = 0.0;   // mean of its voxel centres
  double zmax = -std::numeric_limits<double>::infinity();
  std::vector<double> z;     // heights of its voxels
};

// One column of trunk-band voxels.
struct BandColumn
{
  std::int64_t i = 0, j = 0;
  double sx = 0.0, sy = 0.0;
  std::size_t count = 0;
  std::uint64_t levels = 0;  // bit k: a voxel at band level k
};

// The trunk band [lo, hi) in voxel levels of the map resolution.
struct TrunkBand
{
  double lo = 0.0, hi = 0.0;    // m, map z
  int levels = 0;               // voxel heights in the band, capped at the 64 a mask holds
  std::size_t min_levels = 0;   // voxel heights a trunk column must hold (stem_min_height)
  std::uint64_t base_mask = 0;  // band levels a trunk must reach down into (stem_base_max_z)
};

TrunkBand trunkBand(const LocalisationConfig& config, double resolution);

// Crown columns (ground removed) and trunk-band columns of the voxel centres.
struct VoxelColumns
{
  std::vector<Column> crown;
  std::unordered_map<std::int64_t, std::size_t> crown_of;  // cellKey(i, j) -> index into crown
  std::vector<double> cx, cy;                               // crown[k].x, crown[k].y
  std::vector<BandColumn> band;
  std::unordered_map<std::int64_t, std::size_t> band_of;   // cellKey(i, j) -> index into band
  std::size_t crown_voxels = 0;
};

VoxelColumns buildColumns(const std::vector<Point3>& centers, double resolution, const LocalisationConfig& config,
                          const TrunkBand& band);

// Clusters of crown columns within the tolerance of each other in the plane.
struct Clusters
{
  std::vector<std::vector<std::size_t>> members;  // column indices; ordered by their smallest index
  std::vector<std::size_t> cluster_of;            // per column: its index into members
};

Clusters clusterColumns(const std::vector<double>& cx, const std::vector<double>& cy, double tolerance);

// The crown columns of each tree and the column its top grows from.
struct CrownParts
{
  std::vector<std::vector<std::size_t>> columns;
  std::vector<std::size_t> top;
};

CrownParts splitCrowns(const VoxelColumns& columns, const Clusters& clusters, double resolution,
                       const LocalisationConfig& config, std::size_t* rejected_clusters, std::size_t* split_clusters);

// One MapTree per part (id and row not yet set).
std::vector<MapTree> measureTrees(const VoxelColumns& columns, const CrownParts& parts, const TrunkBand& band,
                                  double resolution, const LocalisationConfig& config);

// Sets out's row_direction, rows and trees (the given trees, ordered row by row along the rows,
// their ids and rows set).
void orderByRows(const std::vector<MapTree>& trees, double row_tolerance, Localisation* out);

}  // namespace localisation
}  // namespace orchard_mapping
