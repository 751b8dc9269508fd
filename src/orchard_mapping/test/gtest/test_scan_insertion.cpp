// Scan insertion: a known scan gives the expected occupied and free voxels; the batch update equals
// sequential OcTree::updateNode; the fast method agrees with octomap_server's per-ray method.
#include <stdexcept>

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <tuple>

#include "orchard_mapping/map_queries.h"
#include "orchard_mapping/scan_insertion.h"

using namespace orchard_mapping;

namespace
{
// (key, depth, log-odds) of every leaf: equal vectors = equal trees.
std::vector<std::tuple<std::uint64_t, unsigned, float>> leaves(const octomap::OcTree& tree)
{
  std::vector<std::tuple<std::uint64_t, unsigned, float>> out;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it)
    out.emplace_back(KeySet::pack(it.getKey()), it.getDepth(), it->getLogOdds());
  std::sort(out.begin(), out.end());
  return out;
}

std::set<std::uint64_t> occupiedVoxels(const octomap::OcTree& tree)
{
  std::set<std::uint64_t> out;
  octomap::OcTreeKey k;
  for (const Point3& p : occupiedCenters(tree, CenterOptions()))
    if (tree.coordToKeyChecked(octomap::point3d(p.x, p.y, p.z), k))
      out.insert(KeySet::pack(k));
  return out;
}

// An organized scan of a wall and a ball in front of a sensor at the origin looking along +x.
octomap::Pointcloud syntheticScan(const octomap::point3d& origin, int w, int h, double wall_x, std::mt19937& rng)
{
  octomap::Pointcloud cloud;
  std::normal_distribution<float> noise(0.0f, 0.003f);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c)
    {
      const float u = (c - 0.5f * (w - 1)) / (0.5f * w), v = (r - 0.5f * (h - 1)) / (0.5f * w);
      octomap::point3d dir(1.0f, u * 0.8f, v * 0.8f);
      dir.normalize();
      // Ball of radius 0.4 at (1.5, 0.3, 0): nearest hit, else the wall x = wall_x.
      const octomap::point3d c0(1.5f, 0.3f, 0.0f);
      const octomap::point3d oc = origin - c0;
      const float b = oc.dot(dir), cc = oc.dot(oc) - 0.16f, disc = b * b - cc;
      float t = (wall_x - origin.x()) / dir.x();
      if (disc > 0.0f && -b - std::sqrt(disc) > 0.0f)
        t = -b - std::sqrt(disc);
      if ((r * w + c) % 97 == 0)
      {
        cloud.push_back(NAN, NAN, NAN);  // invalid pixels
        continue;
      }
      cloud.push_back(origin + dir * (t + noise(rng)));
    }
  return cloud;
}
}  // namespace

TEST(Morton, RoundTripsAndOrdersByLevel)
{
  std::mt19937 rng(1);
  for (int i = 0; i < 1000; ++i)
  {
    const octomap::OcTreeKey k(rng() & 0xffff, rng() & 0xffff, rng() & 0xffff);
    EXPECT_EQ(mortonDecode(mortonCode(k)), k);
  }
  // The top 3 bits are the root's child index.
  const octomap::OcTreeKey k(0x8000, 0x0000, 0x8000);
  EXPECT_EQ(mortonCode(k) >> 45, 5u);
}

TEST(KeySet, InsertsContainsGrowsAndClears)
{
  KeySet set;
  for (std::uint64_t i = 0; i < 100000; ++i)
    EXPECT_TRUE(set.insert(i * 7919));
  EXPECT_FALSE(set.insert(7919));
  EXPECT_EQ(set.size(), 100000u);
  EXPECT_TRUE(set.contains(99999 * 7919ull));
  EXPECT_FALSE(set.contains(3));
  set.clear();
  EXPECT_EQ(set.size(), 0u);
  EXPECT_FALSE(set.contains(7919));
  EXPECT_TRUE(set.insert(5));
  set.clear();  // sparse clear path
  EXPECT_FALSE(set.contains(5));
}

TEST(ScanInserter, KnownRayGivesFreeCellsThenOneOccupied)
{
  octomap::OcTree tree(0.1);
  ScanInserter inserter;
  // Sensor at the centre of a voxel, one point 1 m away along +x.
  const octomap::point3d origin(0.05f, 0.05f, 0.05f);
  octomap::Pointcloud scan;
  scan.push_back(1.05f, 0.05f, 0.05f);
  const InsertionStats s = inserter.insert(tree, scan, origin);
  EXPECT_EQ(s.occupied_keys, 1u);
  EXPECT_EQ(s.free_keys, 10u);  // x = 0.05 ... 0.95
  for (int i = 0; i < 10; ++i)
  {
    const octomap::OcTreeNode* n = tree.search(0.05 + 0.1 * i, 0.05, 0.05);
    ASSERT_NE(n, nullptr) << i;
    EXPECT_FALSE(tree.isNodeOccupied(n)) << i;
    EXPECT_NEAR(n->getLogOdds(), octomap::logodds(0.4), 1e-6);
  }
  const octomap::OcTreeNode* hit = tree.search(1.05, 0.05, 0.05);
  ASSERT_NE(hit, nullptr);
  EXPECT_TRUE(tree.isNodeOccupied(hit));
  EXPECT_NEAR(hit->getLogOdds(), octomap::logodds(0.7), 1e-6);
  EXPECT_EQ(tree.search(1.15, 0.05, 0.05), nullptr);  // behind the hit: unknown
  EXPECT_EQ(tree.search(0.05, 0.15, 0.05), nullptr);  // beside the ray: unknown
}

TEST(ScanInserter, PointBeyondMaxRangeClearsOnlyUpToMaxRange)
{
  octomap::OcTree tree(0.1);
  InsertionConfig config;
  config.max_range = 1.0;
  ScanInserter inserter(config);
  octomap::Pointcloud scan;
  scan.push_back(5.05f, 0.05f, 0.05f);
  const InsertionStats s = inserter.insert(tree, scan, octomap::point3d(0.05f, 0.05f, 0.05f));
  EXPECT_EQ(s.beyond_range, 1u);
  EXPECT_EQ(s.occupied_keys, 0u);
  EXPECT_EQ(tree.search(0.55, 0.05, 0.05) != nullptr, true);
  EXPECT_FALSE(tree.isNodeOccupied(tree.search(0.55, 0.05, 0.05)));
  EXPECT_EQ(tree.search(1.55, 0.05, 0.05), nullptr);  // past max range: untouched
  EXPECT_EQ(tree.search(5.05, 0.05, 0.05), nullptr);  // the far point is not marked occupied
}

TEST(ScanInserter, OccupiedWinsOverFreeInOneScanAndNonFiniteIsCounted)
{
  octomap::OcTree tree(0.1);
  ScanInserter inserter;
  octomap::Pointcloud scan;
  scan.push_back(0.55f, 0.05f, 0.05f);  // ends in a voxel the second ray passes through
  scan.push_back(1.05f, 0.05f, 0.05f);
  scan.push_back(NAN, 0.0f, 0.0f);
  scan.push_back(INFINITY, 0.0f, 0.0f);
  const InsertionStats s = inserter.insert(tree, scan, octomap::point3d(0.05f, 0.05f, 0.05f));
  EXPECT_EQ(s.nonfinite, 2u);
  EXPECT_EQ(s.occupied_keys, 2u);
  EXPECT_TRUE(tree.isNodeOccupied(tree.search(0.55, 0.05, 0.05)));
  EXPECT_NEAR(tree.search(0.55, 0.05, 0.05)->getLogOdds(), octomap::logodds(0.7), 1e-6);
}

TEST(ScanInserter, RepeatedScansSaturateAtTheClampingThresholds)
{
  octomap::OcTree tree(0.1);
  ScanInserter inserter;
  octomap::Pointcloud scan;
  scan.push_back(1.05f, 0.05f, 0.05f);
  for (int i = 0; i < 30; ++i)
    inserter.insert(tree, scan, octomap::point3d(0.05f, 0.05f, 0.05f));
  EXPECT_NEAR(tree.search(1.05, 0.05, 0.05)->getLogOdds(), tree.getClampingThresMaxLog(), 1e-6);
  EXPECT_NEAR(tree.search(0.55, 0.05, 0.05)->getLogOdds(), tree.getClampingThresMinLog(), 1e-6);
}

TEST(BatchUpdate, EqualsSequentialUpdateNode)
{
  std::mt19937 rng(7);
  octomap::OcTree batch(0.1), sequential(0.1);
  const float hit = batch.getProbHitLog(), miss = batch.getProbMissLog();
  for (int round = 0; round < 40; ++round)
  {
    // Keys in a small region so that nodes saturate, prune and get expanded again.
    std::set<std::uint64_t> keys;
    std::vector<KeyUpdate> updates;
    const int n = 200 + static_cast<int>(rng() % 400);
    for (int i = 0; i < n; ++i)
    {
      const octomap::OcTreeKey k(32760 + rng() % 16, 32760 + rng() % 16, 32760 + rng() % 8);
      if (!keys.insert(KeySet::pack(k)).second)
        continue;
      const bool occupied = (k[2] % 8 < 2) ? (rng() % 10 < 8) : (rng() % 10 < 1);
      updates.push_back(KeyUpdate{ mortonCode(k), occupied ? hit : miss });
      sequential.updateNode(k, occupied ? hit : miss, false);
    }
    batchUpdate(batch, updates);
    ASSERT_EQ(batch.size(), sequential.size()) << "round " << round;
    ASSERT_EQ(leaves(batch), leaves(sequential)) << "round " << round;
  }
  // The trees saturated and pruned somewhere, so the test covered expansion and pruning.
  EXPECT_LT(batch.getNumLeafNodes(), 16u * 16u * 8u);
}

TEST(ScanInserter, AgreesWithThePerRayBaseline)
{
  std::mt19937 rng(3);
  octomap::OcTree fast(0.05), per_ray(0.05);
  ScanInserter inserter;
  for (int frame = 0; frame < 8; ++frame)
  {
    const octomap::point3d origin(0.02f * frame, 0.01f * frame, 0.0f);
    const octomap::Pointcloud scan = syntheticScan(origin, 160, 120, 2.5, rng);
    const InsertionStats a = inserter.insert(fast, scan, origin);
    const InsertionStats b = insertPerRay(per_ray, scan, origin, inserter.config());
    EXPECT_EQ(a.occupied_keys, b.occupied_keys);  // the same end voxels
    EXPECT_EQ(a.nonfinite, b.nonfinite);
    EXPECT_NEAR(static_cast<double>(a.free_keys), static_cast<double>(b.free_keys), 0.05 * b.free_keys);
  }
  const auto A = occupiedVoxels(fast), B = occupiedVoxels(per_ray);
  std::size_t common = 0;
  for (auto k : A)
    common += B.count(k);
  const double differ = static_cast<double>(A.size() + B.size() - 2 * common) / B.size();
  EXPECT_GT(B.size(), 1000u);
  EXPECT_LT(differ, 0.01) << A.size() << " vs " << B.size() << " occupied, " << common << " common";
}

TEST(MapQueries, CentersProjectionAndClearBox)
{
  octomap::OcTree tree(0.1);
  ScanInserter inserter;
  octomap::Pointcloud scan;
  scan.push_back(1.05f, 0.05f, 0.05f);
  scan.push_back(1.05f, 0.55f, 1.05f);
  inserter.insert(tree, scan, octomap::point3d(0.05f, 0.05f, 0.05f));
  auto centers = occupiedCenters(tree, CenterOptions());
  ASSERT_EQ(centers.size(), 2u);
  CenterOptions low;
  low.max_z = 0.5;
  EXPECT_EQ(occupiedCenters(tree, low).size(), 1u);
  CenterOptions speckles;
  speckles.filter_speckles = true;  // both are isolated
  EXPECT_EQ(occupiedCenters(tree, speckles).size(), 0u);

  const ProjectedGrid grid = projectMap(tree, -10.0, 10.0);
  ASSERT_GT(grid.width, 0u);
  std::size_t occupied = 0, free = 0;
  for (auto v : grid.data)
  {
    occupied += v == 100;
    free += v == 0;
  }
  EXPECT_EQ(occupied, 2u);
  EXPECT_GT(free, 5u);

  EXPECT_GT(clearBox(tree, octomap::point3d(0.9f, 0.0f, 0.0f), octomap::point3d(1.2f, 0.1f, 0.1f)), 0u);
  EXPECT_EQ(occupiedCenters(tree, CenterOptions()).size(), 1u);
}

TEST(MapQueries, PrunedOccupiedBlockGivesAllItsVoxelCentres)
{
  octomap::OcTree tree(0.1);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k)
        for (int n = 0; n < 20; ++n)
          tree.updateNode(octomap::point3d(0.05f + 0.1f * i, 0.05f + 0.1f * j, 0.05f + 0.1f * k), true);
  EXPECT_EQ(tree.getNumLeafNodes(), 1u);  // pruned into one 0.2 m leaf
  EXPECT_EQ(occupiedCenters(tree, CenterOptions()).size(), 8u);
  CenterOptions coarse;
  coarse.at_resolution = false;
  EXPECT_EQ(occupiedCenters(tree, coarse).size(), 1u);
  // A budget below what the leaf stands for is refused before anything is expanded.
  CenterOptions small;
  small.max_centers = 7;
  EXPECT_THROW(occupiedCenters(tree, small), std::length_error);
  small.max_centers = 8;
  EXPECT_EQ(occupiedCenters(tree, small).size(), 8u);
  small.max_centers = 4;
  small.max_z = 0.1;  // only the lower layer of 4 counts
  EXPECT_EQ(occupiedCenters(tree, small).size(), 4u);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
