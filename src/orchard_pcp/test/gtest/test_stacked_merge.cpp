// mergeStackedClusters: a trunk under the front of a leafy crown is one tree; neighbours stay apart.
#include <gtest/gtest.h>

#include <cmath>

#include "orchard_pcp/stacked_merge.h"
#include "orchard_pcp/stages.h"

using namespace orchard_pcp;

namespace {

// Optical frame (x right, y down, z forward), camera 1 m above the ground, tree stem at depth 2.6 m
// and `x`: a 0.9 m trunk, and the front cap (0.25 m and more ahead of the stem) of a 0.6 m crown
// centred 1.6 m up, the part of a leafy crown a side view sees. Trunk top and cap are ~0.29 m apart.
void addLeafyTree(Cloud& c, float x) {
  const float z0 = 2.6f, ground_y = 1.0f;
  for (float y = ground_y; y >= ground_y - 0.9f; y -= 0.02f)
    for (int k = 0; k < 12; ++k) {
      const float a = static_cast<float>(k) * 2.0f * static_cast<float>(M_PI) / 12.0f;
      c.push_back(Point(x + 0.04f * std::cos(a), y, z0 + 0.04f * std::sin(a)));
    }
  const float cy = ground_y - 1.6f, r = 0.6f;
  for (float dx = -r; dx <= r; dx += 0.02f)
    for (float dy = -r; dy <= r; dy += 0.02f) {
      const float dz2 = r * r - dx * dx - dy * dy;
      if (dz2 < 0.0f) continue;
      const float dz = -std::sqrt(dz2);
      if (dz <= -0.25f) c.push_back(Point(x + dx, cy + dy, z0 + dz));
    }
}

std::size_t sizeOf(const stages::Clusters& cl, std::size_t i) { return cl[i].size(); }

}  // namespace

TEST(StackedMerge, TrunkUnderACrownFrontIsOneTreeAndNeighboursStayApart) {
  Cloud c;
  addLeafyTree(c, 0.0f);
  const std::size_t one_tree = c.size();
  addLeafyTree(c, 1.5f);  // the next tree of the row, 1.5 m along it
  stages::Clusters clusters;
  stages::clustersGrid(c, 0.10, clusters);
  ASSERT_EQ(clusters.size(), 4u) << "the paper's 0.10 m clustering splits each tree into trunk and crown";
  const Eigen::Vector3f up(0.0f, -1.0f, 0.0f);
  EXPECT_EQ(mergeStackedClusters(c, up, 0.30, 50, clusters), 2);
  ASSERT_EQ(clusters.size(), 2u);
  EXPECT_EQ(sizeOf(clusters, 0) + sizeOf(clusters, 1), c.size());
  for (const auto& cl : clusters) {
    // each merged cluster holds the points of one tree only
    const bool first = cl.front() < static_cast<int>(one_tree);
    for (int i : cl) EXPECT_EQ(i < static_cast<int>(one_tree), first);
    EXPECT_EQ(cl.size(), one_tree);
  }
}

TEST(StackedMerge, FarApartInDepthOrSmallClustersAreLeftAlone) {
  Cloud c;
  addLeafyTree(c, 0.0f);
  stages::Clusters clusters;
  stages::clustersGrid(c, 0.10, clusters);
  ASSERT_EQ(clusters.size(), 2u);
  stages::Clusters kept = clusters;
  EXPECT_EQ(mergeStackedClusters(c, Eigen::Vector3f(0.0f, -1.0f, 0.0f), 0.10, 50, kept), 0)
      << "0.29 m apart: more than a 0.10 m gap";
  EXPECT_EQ(kept.size(), 2u);
  kept = clusters;
  EXPECT_EQ(mergeStackedClusters(c, Eigen::Vector3f(0.0f, -1.0f, 0.0f), 0.30, 100000, kept), 0)
      << "clusters under min_points are not merged";
}
