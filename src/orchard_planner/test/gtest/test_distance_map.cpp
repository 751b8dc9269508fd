// DistanceMap: the clearance bound and the exact free test against a brute-force reference.
#include <random>

#include <gtest/gtest.h>

#include "brute_force.h"
#include "orchard_planner/distance_map.h"
#include "orchard_planner/synthetic_map.h"

namespace orchard_planner
{
namespace
{
Box3 box(double x0, double y0, double z0, double x1, double y1, double z1)
{
  Box3 b;
  b.min = Vec3{ x0, y0, z0 };
  b.max = Vec3{ x1, y1, z1 };
  return b;
}

/// Random occupied voxels in [0, 3]^3 plus a known-free frame so the map has its extent.
std::unique_ptr<octomap::OcTree> randomVoxels(double res, int n, unsigned seed)
{
  std::unique_ptr<octomap::OcTree> tree(new octomap::OcTree(res));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 3.0);
  for (int i = 0; i < n; ++i)
    tree->updateNode(octomap::point3d(u(rng), u(rng), u(rng)), true);
  return tree;
}
}  // namespace

TEST(PointBoxDistance, InsideOnFaceAndCorner)
{
  EXPECT_DOUBLE_EQ(pointBoxDistance(Vec3{ 0, 0, 0 }, Vec3{ 0, 0, 0 }, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(pointBoxDistance(Vec3{ 0.5, 0.2, 0.0 }, Vec3{ 0, 0, 0 }, 1.0), 0.0);
  EXPECT_NEAR(pointBoxDistance(Vec3{ 1.5, 0.0, 0.0 }, Vec3{ 0, 0, 0 }, 1.0), 1.0, 1e-12);
  EXPECT_NEAR(pointBoxDistance(Vec3{ 1.5, 1.5, 1.5 }, Vec3{ 0, 0, 0 }, 1.0), std::sqrt(3.0), 1e-12);
}

TEST(DistanceMap, RejectsEmptyMapAndEmptyBox)
{
  DistanceMap map;
  octomap::OcTree empty(0.1);
  EXPECT_NE(map.build(empty, box(0, 0, 0, 1, 1, 1), DistanceMapOptions()), "");
  std::unique_ptr<octomap::OcTree> tree = randomVoxels(0.1, 10, 1);
  EXPECT_NE(map.build(*tree, box(0, 0, 0, 0, 1, 1), DistanceMapOptions()), "");
  EXPECT_FALSE(map.ready());
  EXPECT_FALSE(map.isFree(Vec3{ 0.5, 0.5, 0.5 }, 0.1));
}

// The clearance is a lower bound of the true distance and isFree is exact, on random obstacles.
TEST(DistanceMap, MatchesBruteForceOnRandomVoxels)
{
  for (unsigned seed = 1; seed <= 3; ++seed)
  {
    std::unique_ptr<octomap::OcTree> tree = randomVoxels(0.1, 150, seed);
    DistanceMap map;
    DistanceMapOptions options;
    options.radius = 0.45;
    const Box3 query = box(0.0, 0.0, 0.0, 3.0, 3.0, 3.0);
    ASSERT_EQ(map.build(*tree, query, options), "");
    EXPECT_EQ(map.coarsening(), 0);
    std::mt19937 rng(100 + seed);
    std::uniform_real_distribution<double> u(0.0, 3.0);
    int free_count = 0, blocked = 0;
    for (int i = 0; i < 1500; ++i)
    {
      const Vec3 p{ u(rng), u(rng), u(rng) };
      const double truth = test::bruteDistance(*tree, p, map.maxDistance() + 0.2);
      const double bound = map.clearance(p);
      ASSERT_LE(bound, truth + 1e-6) << "clearance not a lower bound at " << p.x << " " << p.y << " " << p.z;
      ASSERT_LE(bound, map.maxDistance() + 1e-6);
      // ... and a tight one: off by at most three half diagonals (the cell's centre to p, the
      // centre to its nearest obstacle's centre, that centre to the obstacle's cube).
      const double half_diagonal = 0.5 * std::sqrt(3.0) * map.resolution();
      ASSERT_GE(bound, std::min(truth, map.maxDistance()) - 3.0 * half_diagonal - 1e-6)
          << "clearance too loose at " << p.x << " " << p.y << " " << p.z << ": " << bound << " vs " << truth;
      for (double r : { 0.2, 0.45 })
      {
        const bool expect = truth > r;
        ASSERT_EQ(map.isFree(p, r), expect) << "r " << r << " truth " << truth << " at " << p.x << " " << p.y << " "
                                             << p.z;
        (expect ? free_count : blocked)++;
      }
    }
    EXPECT_GT(free_count, 100);
    EXPECT_GT(blocked, 100);
  }
}

// An unchanged map keeps its distance transform; a changed voxel rebuilds it, and counts.
TEST(DistanceMap, RebuildsOnlyWhenTheObstaclesChange)
{
  std::unique_ptr<octomap::OcTree> tree = randomVoxels(0.1, 100, 4);
  const Box3 query = box(0.0, 0.0, 0.0, 3.0, 3.0, 3.0);
  DistanceMapOptions options;
  DistanceMap map;
  ASSERT_EQ(map.build(*tree, query, options), "");
  EXPECT_FALSE(map.lastBuildReused());
  const auto first = map.revision();
  octomap::OcTree same(*tree);
  same.updateNode(octomap::point3d(0.55f, 0.55f, 0.55f), false);  // a new free voxel: no obstacle changes
  ASSERT_EQ(map.build(same, query, options), "");
  EXPECT_TRUE(map.lastBuildReused());
  EXPECT_EQ(map.revision(), first);
  const Vec3 p{ 1.55, 1.55, 1.55 };
  const bool was_free = map.isFree(p, 0.3);
  octomap::OcTree changed(*tree);
  addBox(&changed, Vec3{ 1.5, 1.5, 1.5 }, Vec3{ 1.6, 1.6, 1.6 }, true);
  ASSERT_EQ(map.build(changed, query, options), "");
  EXPECT_FALSE(map.lastBuildReused());
  EXPECT_NE(map.revision(), first);
  EXPECT_FALSE(map.isFree(p, 0.3));
  EXPECT_EQ(test::bruteDistance(changed, p, 1.0), 0.0);
  ASSERT_EQ(map.build(*tree, query, options), "");  // and back
  EXPECT_FALSE(map.lastBuildReused());
  EXPECT_EQ(map.isFree(p, 0.3), was_free);
}

TEST(DistanceMap, UnknownAsOccupied)
{
  // A known-free room 0..4 x 0..4 x 0..3 with one occupied voxel column; unknown outside.
  octomap::OcTree tree(0.1);
  addBox(&tree, Vec3{ 0.0, 0.0, 0.0 }, Vec3{ 4.0, 4.0, 3.0 }, false);
  addBox(&tree, Vec3{ 2.0, 2.0, 0.0 }, Vec3{ 2.1, 2.1, 3.0 }, true);
  const Box3 query = box(0.0, 0.0, 0.0, 4.0, 4.0, 3.0);
  DistanceMapOptions options;
  options.radius = 0.4;
  DistanceMap as_free, as_occupied;
  ASSERT_EQ(as_free.build(tree, query, options), "");
  options.unknown_as_occupied = true;
  ASSERT_EQ(as_occupied.build(tree, query, options), "");
  const Vec3 centre_of_quadrant{ 1.0, 1.0, 1.5 }, near_edge{ 0.15, 1.0, 1.5 }, near_column{ 2.3, 2.05, 1.5 };
  EXPECT_TRUE(as_free.isFree(centre_of_quadrant, 0.4));
  EXPECT_TRUE(as_occupied.isFree(centre_of_quadrant, 0.4));
  EXPECT_TRUE(as_free.isFree(near_edge, 0.4));
  EXPECT_FALSE(as_occupied.isFree(near_edge, 0.4));
  EXPECT_FALSE(as_free.isFree(near_column, 0.4));
  EXPECT_FALSE(as_occupied.isFree(near_column, 0.4));
}

TEST(CoarsenTree, CoarseObstaclesCoverFineOnes)
{
  std::unique_ptr<octomap::OcTree> fine = randomVoxels(0.05, 300, 7);
  addBox(fine.get(), Vec3{ 0.0, 0.0, 0.0 }, Vec3{ 0.5, 0.5, 0.5 }, false);  // some known free space
  for (int levels = 1; levels <= 3; ++levels)
  {
    std::unique_ptr<octomap::OcTree> coarse = coarsenTree(*fine, levels, false);
    EXPECT_NEAR(coarse->getResolution(), 0.05 * (1 << levels), 1e-9);
    for (auto it = fine->begin_leafs(), end = fine->end_leafs(); it != end; ++it)
    {
      if (!fine->isNodeOccupied(*it))
        continue;
      const octomap::OcTreeNode* node = coarse->search(it.getCoordinate());
      ASSERT_NE(node, nullptr);
      EXPECT_TRUE(coarse->isNodeOccupied(node));
    }
  }
  // Partly unknown coarse voxels count as occupied when unknown is occupied.
  octomap::OcTree half(0.1);
  half.updateNode(octomap::point3d(0.05f, 0.05f, 0.05f), false);  // one free voxel of a 0.2 m cube
  std::unique_ptr<octomap::OcTree> unknown_free = coarsenTree(half, 1, false);
  std::unique_ptr<octomap::OcTree> unknown_occ = coarsenTree(half, 1, true);
  const octomap::OcTreeNode* a = unknown_free->search(0.05, 0.05, 0.05);
  const octomap::OcTreeNode* b = unknown_occ->search(0.05, 0.05, 0.05);
  ASSERT_TRUE(a && b);
  EXPECT_FALSE(unknown_free->isNodeOccupied(a));
  EXPECT_TRUE(unknown_occ->isNodeOccupied(b));
}

// Past max_cells the map is coarsened; the free test stays conservative against the fine map.
TEST(DistanceMap, CoarsenedIsConservative)
{
  std::unique_ptr<octomap::OcTree> tree = randomVoxels(0.05, 200, 11);
  DistanceMapOptions options;
  options.radius = 0.3;
  options.max_cells = 40000;
  DistanceMap map;
  ASSERT_EQ(map.build(*tree, box(0.0, 0.0, 0.0, 3.0, 3.0, 3.0), options), "");
  EXPECT_GE(map.coarsening(), 1);
  EXPECT_LE(map.cells(), options.max_cells);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 3.0);
  int accepted = 0;
  for (int i = 0; i < 1500; ++i)
  {
    const Vec3 p{ u(rng), u(rng), u(rng) };
    if (!map.isFree(p, 0.3))
      continue;
    ++accepted;
    ASSERT_GT(test::bruteDistance(*tree, p, 0.4), 0.3);
  }
  EXPECT_GT(accepted, 50);
}

}  // namespace orchard_planner
