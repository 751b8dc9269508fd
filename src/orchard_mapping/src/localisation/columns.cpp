// Ground removal by a height threshold (sec. 4.3) and the voxel columns the later stages work on:
// crown columns above the threshold, trunk-band columns in the band where stems stand.
#include <algorithm>
#include <cmath>

#include "localisation/spatial_index.h"
#include "localisation/stages.h"

namespace orchard_mapping
{
namespace localisation
{
TrunkBand trunkBand(const LocalisationConfig& config, double resolution)
{
  TrunkBand band;
  band.lo = config.ground_z + config.stem_min_z;
  band.hi = config.ground_z + config.stem_max_z;
  band.levels = std::min(64, static_cast<int>(std::ceil((band.hi - band.lo) / resolution)));
  band.min_levels = static_cast<std::size_t>(
      std::min<double>(band.levels, std::max(1.0, std::round(config.stem_min_height / resolution))));
  const int base_levels = std::max(
      1, std::min(band.levels, static_cast<int>(std::ceil((config.stem_base_max_z - config.stem_min_z) / resolution))));
  band.base_mask = base_levels >= 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << base_levels) - 1;
  return band;
}

namespace
{
void addBandVoxel(const Point3& p, std::int64_t i, std::int64_t j, double resolution, const TrunkBand& band,
                  VoxelColumns* out)
{
  auto ins = out->band_of.emplace(cellKey(i, j), out->band.size());
  if (ins.second)
  {
    out->band.emplace_back();
    out->band.back().i = i;
    out->band.back().j = j;
  }
  BandColumn& b = out->band[ins.first->second];
  b.sx += p.x;
  b.sy += p.y;
  ++b.count;
  const int level = std::min(band.levels - 1, static_cast<int>(std::floor((p.z - band.lo) / resolution)));
  b.levels |= std::uint64_t(1) << std::max(0, level);
}

void addCrownVoxel(const Point3& p, std::int64_t i, std::int64_t j, VoxelColumns* out)
{
  ++out->crown_voxels;
  auto ins = out->crown_of.emplace(cellKey(i, j), out->crown.size());
  if (ins.second)
    out->crown.emplace_back();
  Column& c = out->crown[ins.first->second];
  c.x += p.x;  // summed here, averaged in buildColumns
  c.y += p.y;
  c.zmax = std::max(c.zmax, p.z);
  c.z.push_back(p.z);
}
}  // namespace

VoxelColumns buildColumns(const std::vector<Point3>& centers, double resolution, const LocalisationConfig& config,
                          const TrunkBand& band)
{
  VoxelColumns out;
  const double crown_z = config.ground_z + config.ground_threshold;
  for (const Point3& p : centers)
  {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      continue;
    const std::int64_t i = static_cast<std::int64_t>(std::floor(p.x / resolution));
    const std::int64_t j = static_cast<std::int64_t>(std::floor(p.y / resolution));
    if (p.z >= band.lo && p.z < band.hi)
      addBandVoxel(p, i, j, resolution, band, &out);
    if (p.z >= crown_z)
      addCrownVoxel(p, i, j, &out);
  }
  out.cx.resize(out.crown.size());
  out.cy.resize(out.crown.size());
  for (std::size_t k = 0; k < out.crown.size(); ++k)
  {
    out.crown[k].x /= out.crown[k].z.size();
    out.crown[k].y /= out.crown[k].z.size();
    out.cx[k] = out.crown[k].x;
    out.cy[k] = out.crown[k].y;
  }
  return out;
}

}  // namespace localisation
}  // namespace orchard_mapping
