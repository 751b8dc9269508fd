// Which clusters are trees, and the split of a cluster that holds several crown tops (crowns of
// neighbouring trees that touch).
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "localisation/spatial_index.h"
#include "localisation/stages.h"

namespace orchard_mapping
{
namespace localisation
{
namespace
{
// Small clusters are noise; low ones are vegetation, not trees.
bool isTree(const std::vector<Column>& crown, const std::vector<std::size_t>& cluster, double resolution,
            const LocalisationConfig& config)
{
  std::size_t voxels = 0;
  double zmax = -std::numeric_limits<double>::infinity();
  for (std::size_t k : cluster)
  {
    voxels += crown[k].z.size();
    zmax = std::max(zmax, crown[k].zmax);
  }
  return !(voxels < config.min_cluster_voxels || zmax + 0.5 * resolution - config.ground_z < config.min_tree_height);
}

// Tops: local maxima of the crown height (highest column within top_local_radius), then
// non-maximum suppression: a top closer than min_tree_separation to a higher one is part of that
// tree (a branch or a second leader clump), a farther one is another tree's crown. Highest first.
std::vector<std::size_t> crownTops(const VoxelColumns& columns, const Clusters& clusters, std::size_t cluster_index,
                                   const PlaneGrid& grid, double resolution, const LocalisationConfig& config)
{
  const std::vector<Column>& crown = columns.crown;
  const std::vector<double>& cx = columns.cx;
  const std::vector<double>& cy = columns.cy;
  std::vector<std::size_t> candidates;
  for (std::size_t k : clusters.members[cluster_index])
  {
    if (crown[k].zmax + 0.5 * resolution - config.ground_z < config.min_tree_height)
      continue;
    bool is_max = true;
    grid.forNear(cx[k], cy[k], config.top_local_radius, [&](std::size_t m) {
      if (!is_max || m == k || clusters.cluster_of[m] != cluster_index)
        return;
      if (crown[m].zmax > crown[k].zmax || (crown[m].zmax == crown[k].zmax && m < k))
        is_max = false;
    });
    if (is_max)
      candidates.push_back(k);
  }
  std::sort(candidates.begin(), candidates.end(), [&](std::size_t a, std::size_t b) {
    return crown[a].zmax > crown[b].zmax || (crown[a].zmax == crown[b].zmax && a < b);
  });
  std::vector<std::size_t> tops;
  for (std::size_t k : candidates)
  {
    bool separate = true;
    for (std::size_t t : tops)
      separate &= std::hypot(cx[k] - cx[t], cy[k] - cy[t]) >= config.min_tree_separation;
    if (separate)
      tops.push_back(k);
  }
  return tops;
}

// Each column of the cluster to its nearest top.
std::vector<std::vector<std::size_t>> splitByNearestTop(const VoxelColumns& columns,
                                                        const std::vector<std::size_t>& cluster,
                                                        const std::vector<std::size_t>& tops)
{
  const std::vector<double>& cx = columns.cx;
  const std::vector<double>& cy = columns.cy;
  std::vector<std::vector<std::size_t>> parts(tops.size());
  for (std::size_t k : cluster)
  {
    std::size_t best = 0;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t t = 0; t < tops.size(); ++t)
    {
      const double d = std::hypot(cx[k] - cx[tops[t]], cy[k] - cy[tops[t]]);
      if (d < best_d)
      {
        best_d = d;
        best = t;
      }
    }
    parts[best].push_back(k);
  }
  return parts;
}
}  // namespace

CrownParts splitCrowns(const VoxelColumns& columns, const Clusters& clusters, double resolution,
                       const LocalisationConfig& config, std::size_t* rejected_clusters, std::size_t* split_clusters)
{
  const std::vector<Column>& crown = columns.crown;
  const PlaneGrid grid(columns.cx, columns.cy, std::max(config.min_tree_separation, config.top_local_radius));
  CrownParts out;
  for (std::size_t c = 0; c < clusters.members.size(); ++c)
  {
    const std::vector<std::size_t>& cluster = clusters.members[c];
    if (!isTree(crown, cluster, resolution, config))
    {
      ++*rejected_clusters;
      continue;
    }
    const std::vector<std::size_t> tops = crownTops(columns, clusters, c, grid, resolution, config);
    if (tops.size() <= 1)
    {
      out.columns.push_back(cluster);
      std::size_t highest = cluster.front();
      for (std::size_t k : cluster)
        if (crown[k].zmax > crown[highest].zmax)
          highest = k;
      out.top.push_back(tops.empty() ? highest : tops.front());
      continue;
    }
    ++*split_clusters;
    std::vector<std::vector<std::size_t>> parts = splitByNearestTop(columns, cluster, tops);
    for (std::size_t t = 0; t < tops.size(); ++t)
    {
      out.columns.push_back(std::move(parts[t]));
      out.top.push_back(tops[t]);
    }
  }
  return out;
}

}  // namespace localisation
}  // namespace orchard_mapping
