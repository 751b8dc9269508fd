// The stages of localiseTrees one at a time (src/localisation/stages.h): trunk band, ground
// removal into columns, clustering, crown splitting, tree centres, rows. Values chosen exact in
// binary (resolution 0.125 or voxel centres) so the level arithmetic has no rounding at a border.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "localisation/spatial_index.h"
#include "localisation/stages.h"

using namespace orchard_mapping;
using namespace orchard_mapping::localisation;

namespace
{
// Crown columns given directly: (x, y, zmax) with `voxels` voxels each (heights zmax and below).
struct ColumnSpec
{
  double x, y, zmax;
};

VoxelColumns crownColumns(const std::vector<ColumnSpec>& specs, std::size_t voxels = 3)
{
  VoxelColumns out;
  for (const ColumnSpec& s : specs)
  {
    Column c;
    c.x = s.x;
    c.y = s.y;
    c.zmax = s.zmax;
    for (std::size_t k = 0; k < voxels; ++k)
      c.z.push_back(s.zmax - 0.05 * k);
    out.crown.push_back(c);
    out.cx.push_back(s.x);
    out.cy.push_back(s.y);
    out.crown_voxels += voxels;
  }
  return out;
}

Clusters oneCluster(std::size_t n)
{
  Clusters c;
  c.members.emplace_back();
  for (std::size_t k = 0; k < n; ++k)
    c.members[0].push_back(k);
  c.cluster_of.assign(n, 0);
  return c;
}
}  // namespace

TEST(TrunkBand, LevelsAndMasks)
{
  LocalisationConfig c;
  c.stem_min_z = 0.0;
  c.stem_max_z = 1.0;
  c.stem_base_max_z = 0.25;
  c.stem_min_height = 0.5;
  const TrunkBand band = trunkBand(c, 0.125);
  EXPECT_DOUBLE_EQ(band.lo, 0.0);
  EXPECT_DOUBLE_EQ(band.hi, 1.0);
  EXPECT_EQ(band.levels, 8);
  EXPECT_EQ(band.min_levels, 4u);
  EXPECT_EQ(band.base_mask, 0x3u);  // levels 0 and 1: below 0.25 m
  // A band taller than 64 voxels is capped at the 64 bits of a mask.
  c.stem_max_z = 10.0;
  c.stem_base_max_z = 10.0;
  c.stem_min_height = 10.0;
  const TrunkBand tall = trunkBand(c, 0.0625);
  EXPECT_EQ(tall.levels, 64);
  EXPECT_EQ(tall.min_levels, 64u);
  EXPECT_EQ(tall.base_mask, ~std::uint64_t(0));
}

TEST(BuildColumns, GroundIsRemovedAndTheTrunkBandKept)
{
  LocalisationConfig c;
  c.ground_threshold = 0.75;
  c.stem_min_z = 0.0;
  c.stem_max_z = 1.0;
  c.stem_base_max_z = 0.25;
  const double res = 0.125;
  const TrunkBand band = trunkBand(c, res);
  const std::vector<Point3> pts = {
    { 0.0625, 0.0625, 1.0625 }, { 0.0625, 0.0625, 1.5625 },  // one crown column, two voxels
    { 0.5625, 0.0625, 0.8125 },                              // crown (>= 0.75) and band (< 1.0)
    { 1.0625, 1.0625, 0.0625 }, { 1.0625, 1.0625, 0.1875 },  // trunk levels 0 and 1
    { 2.0625, 2.0625, -0.0625 },                             // below the band: ground
    { NAN, 0.0, 1.0 },       { 0.0, INFINITY, 1.0 },          // not finite: skipped
  };
  const VoxelColumns cols = buildColumns(pts, res, c, band);
  ASSERT_EQ(cols.crown.size(), 2u);
  EXPECT_EQ(cols.crown_voxels, 3u);
  EXPECT_DOUBLE_EQ(cols.crown[0].zmax, 1.5625);
  EXPECT_EQ(cols.crown[0].z.size(), 2u);
  EXPECT_DOUBLE_EQ(cols.cx[0], 0.0625);
  EXPECT_DOUBLE_EQ(cols.cy[1], 0.0625);
  EXPECT_EQ(cols.crown_of.at(cellKey(4, 0)), 1u);
  ASSERT_EQ(cols.band.size(), 2u);
  EXPECT_EQ(cols.band[0].levels, std::uint64_t(1) << 6);  // z 0.8125 = level 6
  const BandColumn& trunk = cols.band[cols.band_of.at(cellKey(8, 8))];
  EXPECT_EQ(trunk.levels, 0x3u);
  EXPECT_EQ(trunk.count, 2u);
  EXPECT_DOUBLE_EQ(trunk.sx, 2 * 1.0625);
}

TEST(ClusterColumns, ChainsWithinTheToleranceInAStableOrder)
{
  // A lone column first, then a chain 0.1 m apart (within 0.15 m), then a pair.
  const std::vector<double> x = { 5.0, 0.0, 0.1, 0.2, 2.0, 2.1 }, y = { 0.0, 0.0, 0.0, 0.0, 0.0, 0.0 };
  const Clusters c = clusterColumns(x, y, 0.15);
  ASSERT_EQ(c.members.size(), 3u);
  EXPECT_EQ(c.members[0], std::vector<std::size_t>({ 0 }));
  EXPECT_EQ(c.members[1], std::vector<std::size_t>({ 1, 2, 3 }));
  EXPECT_EQ(c.members[2], std::vector<std::size_t>({ 4, 5 }));
  EXPECT_EQ(c.cluster_of, std::vector<std::size_t>({ 0, 1, 1, 1, 2, 2 }));
  // At exactly the tolerance the columns still join.
  EXPECT_EQ(clusterColumns({ 0.0, 0.25 }, { 0.0, 0.0 }, 0.25).members.size(), 1u);
  EXPECT_TRUE(clusterColumns({}, {}, 0.2).members.empty());
}

TEST(SplitCrowns, TwoTopsSplitSmallAndLowClustersRejected)
{
  // One ridge of columns with tops at x = 0.5 (2.5 m) and x = 1.5 (2.2 m), a 1.5 m valley at 1.0.
  std::vector<ColumnSpec> specs;
  for (int k = 0; k <= 40; ++k)
  {
    const double x = 0.05 * k;
    const double z = x <= 1.0 ? 2.5 - std::fabs(x - 0.5) * 2.0 : 2.2 - std::fabs(x - 1.5) * 1.4;
    specs.push_back({ x, 0.0, z });
  }
  VoxelColumns cols = crownColumns(specs);
  Clusters clusters = oneCluster(specs.size());
  // A speckle of 2 columns (6 voxels < 30) and a 0.8 m bush (lower than min_tree_height).
  for (const ColumnSpec& s : { ColumnSpec{ 5.0, 5.0, 2.0 }, ColumnSpec{ 5.05, 5.0, 2.0 } })
  {
    VoxelColumns extra = crownColumns({ s });
    cols.crown.push_back(extra.crown[0]);
    cols.cx.push_back(s.x);
    cols.cy.push_back(s.y);
  }
  clusters.members.push_back({ 41, 42 });
  clusters.cluster_of.insert(clusters.cluster_of.end(), { 1, 1 });
  clusters.members.emplace_back();
  for (int k = 0; k < 12; ++k)
  {
    VoxelColumns extra = crownColumns({ { -3.0 + 0.05 * k, 0.0, 0.8 } });
    cols.crown.push_back(extra.crown[0]);
    cols.cx.push_back(-3.0 + 0.05 * k);
    cols.cy.push_back(0.0);
    clusters.members.back().push_back(43 + k);
    clusters.cluster_of.push_back(2);
  }
  std::size_t rejected = 0, split = 0;
  LocalisationConfig c;
  c.min_tree_separation = 0.8;  // the tops are 1 m apart
  const CrownParts parts = splitCrowns(cols, clusters, 0.05, c, &rejected, &split);
  EXPECT_EQ(rejected, 2u);
  EXPECT_EQ(split, 1u);
  ASSERT_EQ(parts.columns.size(), 2u);
  EXPECT_EQ(parts.top, std::vector<std::size_t>({ 10, 30 }));  // highest top first
  // Each column to its nearest top; the valley column (equidistant) to the first.
  EXPECT_EQ(parts.columns[0].size(), 21u);
  EXPECT_EQ(parts.columns[1].size(), 20u);
  EXPECT_EQ(parts.columns[0].back(), 20u);
}

TEST(MeasureTrees, CentresHeightAndCrownWidth)
{
  // A flat 5 x 5 crown at 2.0 m centred on (1.025, 1.025); a trunk column under (1.125, 1.025)
  // through the whole band; voxel centres on the 0.05 m grid.
  const double res = 0.05;
  std::vector<Point3> pts;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      pts.push_back(Point3{ 0.925 + 0.05 * i, 0.925 + 0.05 * j, 1.975 });
  for (int k = 0; k < 17; ++k)
    pts.push_back(Point3{ 1.125, 1.025, 0.075 + 0.05 * k });
  LocalisationConfig c;
  c.ground_threshold = 1.0;  // the trunk's upper voxels are not crown
  const TrunkBand band = trunkBand(c, res);
  const VoxelColumns cols = buildColumns(pts, res, c, band);
  CrownParts parts;
  parts.columns.emplace_back();
  for (std::size_t k = 0; k < cols.crown.size(); ++k)
    parts.columns[0].push_back(k);
  parts.top.push_back(0);
  for (const char* method : { "auto", "top", "bbox" })
  {
    c.centre_method = method;
    const std::vector<MapTree> trees = measureTrees(cols, parts, band, res, c);
    ASSERT_EQ(trees.size(), 1u);
    const MapTree& t = trees[0];
    EXPECT_EQ(t.voxels, 25u);
    EXPECT_NEAR(t.height, 2.0, 1e-9);
    EXPECT_NEAR(t.bbox_x, 1.025, 1e-9);
    EXPECT_NEAR(t.top_x, 1.025, 1e-9);  // every column within top_band: the crown's middle
    EXPECT_NEAR(t.top_y, 1.025, 1e-9);
    EXPECT_TRUE(t.has_stem);
    EXPECT_EQ(t.stem_levels, 17u);
    EXPECT_NEAR(t.stem_x, 1.125, 1e-9);
    EXPECT_NEAR(t.stem_y, 1.025, 1e-9);
    const std::string expected = std::string(method) == "auto" ? "stem" : method;
    EXPECT_EQ(t.centre_source, expected);
    const double cx = expected == "stem" ? 1.125 : 1.025;
    EXPECT_NEAR(t.x, cx, 1e-9);
    // The farthest column centre from the centre, plus half a voxel, both ways.
    EXPECT_NEAR(t.crown_width, 2.0 * (std::hypot(std::fabs(0.925 - cx), 0.1) + 0.025), 1e-9);
  }
}

TEST(OrderByRows, IdsRowByRowAlongTheRows)
{
  // Two rows along x, 4 m apart, given out of order.
  std::vector<MapTree> trees;
  for (const auto& xy : std::vector<std::pair<double, double>>{ { 3.0, 4.0 }, { 0.0, 0.0 }, { 1.5, 4.0 },
                                                                { 3.0, 0.0 }, { 0.0, 4.0 }, { 1.5, 0.0 } })
  {
    MapTree t;
    t.x = xy.first;
    t.y = xy.second;
    trees.push_back(t);
  }
  Localisation loc;
  orderByRows(trees, 1.0, &loc);
  EXPECT_NEAR(loc.row_direction, 0.0, 1e-9);
  ASSERT_EQ(loc.rows.size(), 2u);
  ASSERT_EQ(loc.trees.size(), 6u);
  for (std::size_t k = 0; k < 6; ++k)
  {
    EXPECT_EQ(loc.trees[k].id, k);
    EXPECT_EQ(loc.trees[k].row, static_cast<int>(k / 3));
    EXPECT_NEAR(loc.trees[k].x, 1.5 * (k % 3), 1e-9);
  }
  EXPECT_NEAR(loc.rows[1].across, 4.0, 1e-9);
  EXPECT_NEAR(loc.rows[1].along_min, 0.0, 1e-9);
  EXPECT_NEAR(loc.rows[1].along_max, 3.0, 1e-9);
  EXPECT_EQ(loc.rows[1].trees, std::vector<std::size_t>({ 3, 4, 5 }));
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
