// Per tree: the paper's bounding-box centre, the crown-top centre, the stem centre where the trunk
// is mapped, the centre centre_method picks, the height and the crown width.
#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <unordered_set>

#include "localisation/spatial_index.h"
#include "localisation/stages.h"

namespace orchard_mapping
{
namespace localisation
{
namespace
{
// Voxel count, bounding-box centre and height (to the top of the top column's highest voxel).
void measureCrown(const VoxelColumns& columns, const std::vector<std::size_t>& part, std::size_t top_column,
                  double resolution, double ground_z, MapTree* tree)
{
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (std::size_t k : part)
  {
    tree->voxels += columns.crown[k].z.size();
    xmin = std::min(xmin, columns.cx[k]);
    xmax = std::max(xmax, columns.cx[k]);
    ymin = std::min(ymin, columns.cy[k]);
    ymax = std::max(ymax, columns.cy[k]);
  }
  tree->bbox_x = 0.5 * (xmin + xmax);
  tree->bbox_y = 0.5 * (ymin + ymax);
  tree->height = columns.crown[top_column].zmax + 0.5 * resolution - ground_z;
}

// The columns reaching within top_band of the highest voxel, 8-connected to the top column and
// within top_radius of it; their centroid (one weight per column: the middle of the crown's top,
// whatever the number of voxels each column holds).
void crownTopCentre(const VoxelColumns& columns, const std::vector<std::size_t>& part_of, std::size_t part_index,
                    std::size_t top_column, double resolution, const LocalisationConfig& config, MapTree* tree)
{
  const std::vector<double>& cx = columns.cx;
  const std::vector<double>& cy = columns.cy;
  const double ztop = columns.crown[top_column].zmax;
  const std::int64_t ti = static_cast<std::int64_t>(std::floor(cx[top_column] / resolution));
  const std::int64_t tj = static_cast<std::int64_t>(std::floor(cy[top_column] / resolution));
  std::unordered_set<std::int64_t> visited{ cellKey(ti, tj) };
  std::vector<std::tuple<std::int64_t, std::int64_t, std::size_t>> cells{ std::make_tuple(ti, tj, top_column) };
  double sx = 0.0, sy = 0.0;
  std::size_t sn = 0;
  for (std::size_t head = 0; head < cells.size(); ++head)
  {
    const std::int64_t i = std::get<0>(cells[head]), j = std::get<1>(cells[head]);
    const std::size_t k = std::get<2>(cells[head]);
    sx += cx[k];
    sy += cy[k];
    ++sn;
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj)
      {
        const std::int64_t key = cellKey(i + di, j + dj);
        if (!visited.insert(key).second)
          continue;
        auto it = columns.crown_of.find(key);
        if (it == columns.crown_of.end() || part_of[it->second] != part_index)
          continue;
        if (columns.crown[it->second].zmax < ztop - config.top_band - 1e-9)
          continue;
        if (std::hypot(cx[it->second] - cx[top_column], cy[it->second] - cy[top_column]) > config.top_radius)
          continue;
        cells.emplace_back(i + di, j + dj, it->second);
      }
  }
  tree->top_x = sx / sn;
  tree->top_y = sy / sn;
}

// The trunk-band columns at their cell centres, bucketed for the stem search near a crown top.
class StemFinder
{
public:
  StemFinder(const VoxelColumns& columns, const TrunkBand& trunk, double resolution, const LocalisationConfig& config)
    : band_(columns.band)
    , band_of_(columns.band_of)
    , trunk_(trunk)
    , config_(config)
    , bx_(cellCentres(columns.band, resolution, true))
    , by_(cellCentres(columns.band, resolution, false))
    , grid_(bx_, by_, std::max(config.stem_search_radius, config.stem_radius) + 2.0 * resolution)
  {
  }

  // The band column near the top whose 3x3 neighbourhood spans the most voxel heights; where it
  // spans enough, the trunk's axis by mean shift from it.
  void find(MapTree* tree) const
  {
    std::size_t best = bestColumn(tree->top_x, tree->top_y, &tree->stem_levels);
    if (best < band_.size() && tree->stem_levels >= trunk_.min_levels)
      meanShift(bx_[best], by_[best], tree);
  }

private:
  static std::vector<double> cellCentres(const std::vector<BandColumn>& band, double resolution, bool x)
  {
    std::vector<double> out(band.size());
    for (std::size_t k = 0; k < band.size(); ++k)
      out[k] = ((x ? band[k].i : band[k].j) + 0.5) * resolution;
    return out;
  }

  void neighbourhood(std::size_t k, std::uint64_t* levels, std::size_t* count) const
  {
    *levels = 0;
    *count = 0;
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj)
      {
        auto it = band_of_.find(cellKey(band_[k].i + di, band_[k].j + dj));
        if (it == band_of_.end())
          continue;
        *levels |= band_[it->second].levels;
        *count += band_[it->second].count;
      }
  }

  // band_.size() when no column near (x, y) reaches down to the trunk base.
  std::size_t bestColumn(double x, double y, std::size_t* best_levels) const
  {
    std::size_t best = band_.size(), best_count = 0;
    *best_levels = 0;
    double best_d = std::numeric_limits<double>::infinity();
    grid_.forNear(x, y, config_.stem_search_radius, [&](std::size_t k) {
      std::uint64_t levels;
      std::size_t count;
      neighbourhood(k, &levels, &count);
      if (!(levels & trunk_.base_mask))
        return;  // not reaching down to the base: branch bases or crown, not a trunk
      const std::size_t n_levels = static_cast<std::size_t>(__builtin_popcountll(levels));
      const double d = std::hypot(bx_[k] - x, by_[k] - y);
      if (n_levels > *best_levels || (n_levels == *best_levels && count > best_count) ||
          (n_levels == *best_levels && count == best_count && d < best_d))
      {
        best = k;
        *best_levels = n_levels;
        best_count = count;
        best_d = d;
      }
    });
    return best;
  }

  // Centroid of the band voxels within stem_radius, the disc moved to the centroid until it
  // settles (mean shift): the trunk's axis, not the centre of the column that won.
  void meanShift(double sx, double sy, MapTree* tree) const
  {
    for (int iteration = 0; iteration < 10; ++iteration)
    {
      double tx = 0.0, ty = 0.0;
      std::size_t tn = 0;
      grid_.forNear(sx, sy, config_.stem_radius, [&](std::size_t k) {
        tx += band_[k].sx;
        ty += band_[k].sy;
        tn += band_[k].count;
      });
      if (tn == 0)
        break;
      const double moved = std::hypot(tx / tn - sx, ty / tn - sy);
      sx = tx / tn;
      sy = ty / tn;
      tree->has_stem = true;
      if (moved < 1e-4)
        break;
    }
    tree->stem_x = sx;
    tree->stem_y = sy;
  }

  const std::vector<BandColumn>& band_;
  const std::unordered_map<std::int64_t, std::size_t>& band_of_;
  const TrunkBand& trunk_;
  const LocalisationConfig& config_;
  const std::vector<double> bx_, by_;  // before grid_, which refers to them
  const PlaneGrid grid_;
};

void chooseCentre(const std::string& method, MapTree* tree)
{
  if (method == "bbox")
  {
    tree->x = tree->bbox_x;
    tree->y = tree->bbox_y;
    tree->centre_source = "bbox";
  }
  else if ((method == "stem" || method == "auto") && tree->has_stem)
  {
    tree->x = tree->stem_x;
    tree->y = tree->stem_y;
    tree->centre_source = "stem";
  }
  else
  {
    tree->x = tree->top_x;
    tree->y = tree->top_y;
    tree->centre_source = "top";
  }
}

// Twice the farthest horizontal reach of the part's columns (to their far voxel edge) from the centre.
double crownWidth(const VoxelColumns& columns, const std::vector<std::size_t>& part, double resolution,
                  const MapTree& tree)
{
  double reach = 0.0;
  for (std::size_t k : part)
    reach = std::max(reach, std::hypot(columns.cx[k] - tree.x, columns.cy[k] - tree.y) + 0.5 * resolution);
  return 2.0 * reach;
}
}  // namespace

std::vector<MapTree> measureTrees(const VoxelColumns& columns, const CrownParts& parts, const TrunkBand& band,
                                  double resolution, const LocalisationConfig& config)
{
  const StemFinder stems(columns, band, resolution, config);
  std::vector<std::size_t> part_of(columns.crown.size(), parts.columns.size());
  for (std::size_t p = 0; p < parts.columns.size(); ++p)
    for (std::size_t k : parts.columns[p])
      part_of[k] = p;
  std::vector<MapTree> trees;
  for (std::size_t p = 0; p < parts.columns.size(); ++p)
  {
    // The top of a split part is its own crown top, not the highest column of the part (which
    // may be a neighbour's flank that reaches across the split line).
    const std::size_t top_column = parts.top[p];
    MapTree tree;
    measureCrown(columns, parts.columns[p], top_column, resolution, config.ground_z, &tree);
    crownTopCentre(columns, part_of, p, top_column, resolution, config, &tree);
    stems.find(&tree);
    chooseCentre(config.centre_method, &tree);
    tree.crown_width = crownWidth(columns, parts.columns[p], resolution, tree);
    trees.push_back(tree);
  }
  return trees;
}

}  // namespace localisation
}  // namespace orchard_mapping
