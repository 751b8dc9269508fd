// Each stage on small clouds with a known answer, and each grid implementation against the PCL
// one it replaces.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "orchard_pcp/stages.h"
#include "scenes.h"

using namespace orchard_pcp;

namespace {

std::vector<std::array<float, 3>> sortedPoints(const Cloud& c) {
  std::vector<std::array<float, 3>> v;
  for (const auto& p : c.points) v.push_back({p.x, p.y, p.z});
  std::sort(v.begin(), v.end());
  return v;
}

std::set<std::vector<int>> asSet(const stages::Clusters& c) { return {c.begin(), c.end()}; }

}  // namespace

TEST(NanRemoval, DropsNonFiniteAndAbsurdPoints) {
  Cloud c;
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  c.push_back(Point(0, 0, 1));
  c.push_back(Point(nan, 0, 1));
  c.push_back(Point(0, inf, 1));
  c.push_back(Point(0, 0, 1e9f));
  c.push_back(Point(1, 2, 3));
  Cloud out;
  stages::removeNaN(c, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out.height, 1u);
  EXPECT_FLOAT_EQ(out[1].z, 3.0f);
}

TEST(Roi, FrustumContainsAndBoundaryDistance) {
  RoiConfig rc;
  rc.half_angle_x_deg = 45.0;
  rc.half_angle_y_deg = 45.0;
  rc.z_min = 0.5;
  rc.z_max = 4.0;
  const Roi roi = makeRoi(rc);
  EXPECT_TRUE(roi.contains(Point(0, 0, 2)));
  EXPECT_FALSE(roi.contains(Point(2.1f, 0, 2)));   // beyond 45 deg
  EXPECT_FALSE(roi.contains(Point(0, 0, 0.4f)));   // nearer than z_min
  EXPECT_FALSE(roi.contains(Point(0, 0, 4.1f)));
  EXPECT_FALSE(roi.contains(Point(std::numeric_limits<float>::quiet_NaN(), 0, 2)));
  // On the axis at z = 2: the side planes are 2 sin(45 deg) away, z_min's 1.5 m.
  EXPECT_NEAR(roi.boundaryDistance(Eigen::Vector3f(0, 0, 2)), 2.0 / std::sqrt(2.0), 1e-5);
  EXPECT_NEAR(roi.boundaryDistance(Eigen::Vector3f(0, 0, 3.5f)), 0.5, 1e-5);
  EXPECT_NEAR(roi.boundaryDistance(Eigen::Vector3f(1.9f, 0, 2)), 0.1 / std::sqrt(2.0), 1e-5);
}

TEST(Roi, Box) {
  RoiConfig rc;
  rc.shape = RoiShape::kBox;
  const Roi roi = makeRoi(rc);  // x [-1, 1], y [-2, 2], z [0.2, 3.5]
  EXPECT_TRUE(roi.contains(Point(0.9f, 1.9f, 3.4f)));
  EXPECT_FALSE(roi.contains(Point(1.1f, 0, 1)));
  EXPECT_NEAR(roi.boundaryDistance(Eigen::Vector3f(0.9f, 0, 1)), 0.1, 1e-5);
}

TEST(Voxel, GridEqualsPcl) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 5; ++trial) {
    Cloud::Ptr in(new Cloud(test::randomCloud(rng, 5000, 0.5f)));
    for (double leaf : {0.01, 0.03, 0.1}) {
      Cloud a, b;
      stages::voxelPcl(in, leaf, a);
      stages::voxelGrid(*in, leaf, b);
      ASSERT_EQ(a.size(), b.size()) << "leaf " << leaf;
      const auto pa = sortedPoints(a), pb = sortedPoints(b);
      for (std::size_t i = 0; i < pa.size(); ++i)
        for (int k = 0; k < 3; ++k) ASSERT_NEAR(pa[i][k], pb[i][k], 1e-5);
    }
  }
}

TEST(Voxel, CentroidOfOneVoxel) {
  Cloud in;
  in.push_back(Point(0.101f, 0.101f, 1.101f));
  in.push_back(Point(0.109f, 0.109f, 1.109f));
  in.push_back(Point(0.5f, 0.5f, 1.5f));
  Cloud out;
  stages::voxelGrid(in, 0.1, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_NEAR(out[0].x, 0.105f, 1e-6);
}

TEST(Outliers, MeanKnnDistancesAreExact) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 3; ++trial) {
    const Cloud in = test::blobCloud(rng, 6, 300, 100);
    std::vector<float> d;
    stages::meanKnnDistances(in, 10, d);
    for (std::size_t i = 0; i < in.size(); i += 37) {
      std::vector<float> all;
      for (const auto& q : in.points) all.push_back((q.getVector3fMap() - in[i].getVector3fMap()).norm());
      std::sort(all.begin(), all.end());
      double s = 0;
      for (int k = 1; k <= 10; ++k) s += all[k];
      ASSERT_NEAR(d[i], s / 10.0, 1e-5) << "point " << i;
    }
  }
}

TEST(Outliers, GridEqualsPcl) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 4; ++trial) {
    Cloud::Ptr in(new Cloud(test::blobCloud(rng, 5, 400, 200)));
    for (int k : {8, 50}) {
      Cloud a, b;
      stages::outliersPcl(in, k, 1.0, a);
      stages::outliersGrid(*in, k, 1.0, b);
      EXPECT_LT(a.size(), in->size());
      ASSERT_EQ(a.size(), b.size()) << "k " << k;
      EXPECT_EQ(sortedPoints(a), sortedPoints(b));
    }
  }
}

TEST(Outliers, IsolatedPointsRemoved) {
  test::Scene s;
  s.noise = 0.002f;
  s.wall(1.0f, -0.5f, 0.5f, 2.0f, 1.0f, 0.02f);
  s.blob(0.0f, -1.0f, 1.0f, 0.3f, 10);  // sparse, away from the wall
  s.finish();
  Cloud out;
  stages::outliersGrid(s.cloud, 50, 1.0, out);
  int far = 0;
  for (const auto& p : out.points) far += p.z < 1.5f ? 1 : 0;
  EXPECT_EQ(far, 0);
}

TEST(Mls, SmoothsANoisyPlane) {
  test::Scene s;
  s.noise = 0.01f;
  s.wall(1.0f, -0.5f, 0.5f, 2.0f, 1.0f, 0.01f);
  s.finish();
  Cloud::Ptr in(new Cloud(s.cloud));
  for (bool grid : {false, true}) {
    Cloud out;
    if (grid)
      stages::mlsGrid(*in, 0.05, 2, out);
    else
      stages::mlsPcl(in, 0.05, 2, out);
    ASSERT_GT(out.size(), in->size() * 9 / 10);
    double before = 0, after = 0;
    for (const auto& p : in->points) before += (p.z - 2.0) * (p.z - 2.0);
    for (const auto& p : out.points) after += (p.z - 2.0) * (p.z - 2.0);
    EXPECT_LT(std::sqrt(after / out.size()), 0.5 * std::sqrt(before / in->size())) << (grid ? "grid" : "pcl");
  }
}

TEST(Mls, FastEqualsPcl) {
  std::mt19937 rng(9);
  for (int order : {0, 1, 2}) {
    Cloud::Ptr in(new Cloud(test::blobCloud(rng, 6, 300, 100)));
    Cloud a, b;
    stages::mlsPcl(in, 0.08, order, a);
    stages::mlsGrid(*in, 0.08, order, b);
    ASSERT_EQ(a.size(), b.size()) << "order " << order;
    // The same computation in another summation order: equal to float precision, except for a few
    // ill-conditioned fits (a handful of neighbours) where it stays well below a millimetre.
    std::vector<double> diff;
    for (std::size_t i = 0; i < a.size(); ++i) diff.push_back((a[i].getVector3fMap() - b[i].getVector3fMap()).norm());
    std::sort(diff.begin(), diff.end());
    EXPECT_LT(diff[diff.size() * 99 / 100], 1e-5) << "order " << order;
    EXPECT_LT(diff.back(), 5e-4) << "order " << order;
  }
}

TEST(Ground, FindsTheGroundPlaneOrientedUp) {
  test::Scene s;
  s.ground(1.2f, -1.0f, 1.0f, 1.0f, 3.0f, 0.03f);
  s.cylinder(1.2f, 0.0f, 2.0f, 0.15f, 1.5f, 0.03f);
  s.finish();
  Cloud::Ptr in(new Cloud(s.cloud));
  Eigen::Vector4f plane;
  std::vector<int> inliers;
  ASSERT_TRUE(stages::groundPlane(in, GroundConfig(), Eigen::Vector3f(0, -1, 0), plane, inliers));
  EXPECT_NEAR(plane[1], -1.0, 0.01);  // normal up = -y
  EXPECT_NEAR(plane[3], 1.2, 0.01);   // -y + 1.2 = 0 at y = 1.2
  EXPECT_GT(inliers.size(), 3000u);
  Cloud rest, ground;
  stages::splitByIndices(*in, inliers, rest, ground);
  EXPECT_EQ(rest.size() + ground.size(), in->size());
  for (const auto& p : ground.points) EXPECT_NEAR(p.y, 1.2, 0.06);
}

TEST(Ground, NoPlaneWithTooFewPoints) {
  Cloud::Ptr in(new Cloud);
  in->push_back(Point(0, 0, 1));
  in->push_back(Point(1, 0, 1));
  Eigen::Vector4f plane;
  std::vector<int> inliers;
  EXPECT_FALSE(stages::groundPlane(in, GroundConfig(), Eigen::Vector3f(0, -1, 0), plane, inliers));
}

TEST(Clusters, TwoCylindersTwoClusters) {
  test::Scene s;
  s.cylinder(1.2f, -0.5f, 2.5f, 0.15f, 1.8f, 0.02f);
  s.cylinder(1.2f, 0.5f, 2.5f, 0.15f, 2.2f, 0.02f);
  s.finish();
  Cloud::Ptr in(new Cloud(s.cloud));
  stages::Clusters a, b;
  stages::clustersPcl(in, 0.1, true, a);
  stages::clustersGrid(*in, 0.1, b);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(asSet(a), asSet(b));
  EXPECT_GT(a[0].size(), a[1].size());  // largest first: the taller cylinder
}

TEST(Clusters, GridEqualsPclOnRandomClouds) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 8; ++trial) {
    Cloud::Ptr in(new Cloud(test::blobCloud(rng, 8, 150, 400)));
    for (double tol : {0.03, 0.1, 0.25}) {
      stages::Clusters a, b, c;
      stages::clustersPcl(in, tol, true, a);
      stages::clustersPcl(in, tol, false, c);
      stages::clustersGrid(*in, tol, b);
      ASSERT_EQ(a.size(), b.size()) << "tolerance " << tol;
      EXPECT_EQ(asSet(a), asSet(b));
      EXPECT_EQ(asSet(a), asSet(c));
    }
  }
}
