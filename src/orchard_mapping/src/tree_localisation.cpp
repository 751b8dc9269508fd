// Tree and row localisation: the validation of its config and the order of its stages
// (src/localisation/stages.h, one file per stage).
#include "orchard_mapping/tree_localisation.h"

#include <cmath>

#include "localisation/ranges.h"
#include "localisation/stages.h"

namespace orchard_mapping
{
using localisation::inClosed;
using localisation::inOpenClosed;
using localisation::rangeError;

std::string LocalisationConfig::validate() const
{
  if (!std::isfinite(ground_z))
    return rangeError("ground_z", ground_z, "finite numbers");
  if (!inOpenClosed(ground_threshold, 0.0, 10.0))
    return rangeError("ground_threshold", ground_threshold, "(0, 10] m");
  if (!inOpenClosed(cluster_tolerance, 0.0, 10.0))
    return rangeError("cluster_tolerance", cluster_tolerance, "(0, 10] m");
  if (min_cluster_voxels < 1 || min_cluster_voxels > 1000000000)
    return rangeError("min_cluster_voxels", static_cast<double>(min_cluster_voxels), "[1, 1e9]");
  if (!inClosed(min_tree_height, 0.0, 100.0))
    return rangeError("min_tree_height", min_tree_height, "[0, 100] m");
  if (!inOpenClosed(min_tree_separation, 0.0, 100.0))
    return rangeError("min_tree_separation", min_tree_separation, "(0, 100] m");
  if (centre_method != "bbox" && centre_method != "top" && centre_method != "stem" && centre_method != "auto")
    return "centre_method = '" + centre_method + "' is not one of bbox, top, stem, auto";
  if (!inOpenClosed(top_local_radius, 0.0, 10.0))
    return rangeError("top_local_radius", top_local_radius, "(0, 10] m");
  if (!inOpenClosed(top_band, 0.0, 10.0))
    return rangeError("top_band", top_band, "(0, 10] m");
  if (!inOpenClosed(top_radius, 0.0, 10.0))
    return rangeError("top_radius", top_radius, "(0, 10] m");
  if (!inClosed(stem_min_z, -10.0, 10.0))
    return rangeError("stem_min_z", stem_min_z, "[-10, 10] m");
  if (!(std::isfinite(stem_max_z) && stem_max_z > stem_min_z && stem_max_z <= 10.0))
    return rangeError("stem_max_z", stem_max_z, "(stem_min_z, 10] m");
  if (!inOpenClosed(stem_search_radius, 0.0, 10.0))
    return rangeError("stem_search_radius", stem_search_radius, "(0, 10] m");
  if (!inOpenClosed(stem_min_height, 0.0, 10.0))
    return rangeError("stem_min_height", stem_min_height, "(0, 10] m");
  if (!(std::isfinite(stem_base_max_z) && stem_base_max_z > stem_min_z && stem_base_max_z <= stem_max_z))
    return rangeError("stem_base_max_z", stem_base_max_z, "(stem_min_z, stem_max_z] m");
  if (!inOpenClosed(stem_radius, 0.0, 1.0))
    return rangeError("stem_radius", stem_radius, "(0, 1] m");
  if (!inOpenClosed(row_tolerance, 0.0, 100.0))
    return rangeError("row_tolerance", row_tolerance, "(0, 100] m");
  return "";
}

std::string localiseTrees(const std::vector<Point3>& centers, double resolution, const LocalisationConfig& config,
                          Localisation* out)
{
  std::string error = config.validate();
  if (!error.empty())
    return error;
  if (!(std::isfinite(resolution) && resolution > 0.0))
    return rangeError("resolution", resolution, "(0, inf) m");

  Localisation result;
  result.input_voxels = centers.size();
  const localisation::TrunkBand band = localisation::trunkBand(config, resolution);
  const localisation::VoxelColumns columns = localisation::buildColumns(centers, resolution, config, band);
  result.crown_voxels = columns.crown_voxels;
  const localisation::Clusters clusters = localisation::clusterColumns(columns.cx, columns.cy, config.cluster_tolerance);
  result.clusters = clusters.members.size();
  const localisation::CrownParts parts = localisation::splitCrowns(columns, clusters, resolution, config,
                                                                   &result.rejected_clusters, &result.split_clusters);
  localisation::orderByRows(localisation::measureTrees(columns, parts, band, resolution, config), config.row_tolerance,
                            &result);
  *out = result;
  return "";
}

}  // namespace orchard_mapping
