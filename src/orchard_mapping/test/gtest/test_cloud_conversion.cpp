// PointCloud2 checks and conversion to the map frame, without a master.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include <octomap/OcTree.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2/LinearMath/Quaternion.h>

#include <orchard_plumbing/cloud_check.h>
#include <orchard_plumbing/cloud_layout.h>

#include "orchard_mapping/cloud_conversion.h"

using namespace orchard_mapping;

namespace
{
// An organized cloud like the simulator's: x y z rgb float32, point_step 16.
sensor_msgs::PointCloud2 cloud(int w, int h)
{
  sensor_msgs::PointCloud2 c = orchard_plumbing::xyzRgbCloud(w, h);
  c.header.frame_id = "camera_depth_optical_frame";
  sensor_msgs::PointCloud2Iterator<float> x(c, "x"), y(c, "y"), z(c, "z");
  for (int i = 0; i < w * h; ++i, ++x, ++y, ++z)
  {
    *x = 0.01f * i;
    *y = 0.0f;
    *z = 1.0f;
  }
  return c;
}
}  // namespace

TEST(CloudConversion, TransformsFinitePointsAndCountsNaN)
{
  sensor_msgs::PointCloud2 c = cloud(4, 2);
  EXPECT_EQ(c.point_step, 16u);
  sensor_msgs::PointCloud2Iterator<float> x(c, "x");
  *(x + 3) = NAN;  // an invalid pixel
  RigidTransform T;  // optical (z forward) -> map looking down from 3 m: z_map = 3 - z
  const float r[9] = { 1, 0, 0, 0, -1, 0, 0, 0, -1 };
  std::memcpy(T.r, r, sizeof(r));
  T.t[2] = 3.0f;
  std::vector<float> xyz;
  CloudStats stats;
  ASSERT_EQ(cloudToMap(c, T, CloudFilter(), &xyz, &stats), "");
  EXPECT_EQ(stats.points, 8u);
  EXPECT_EQ(stats.nonfinite, 1u);
  EXPECT_EQ(stats.kept, 7u);
  ASSERT_EQ(xyz.size(), 21u);
  EXPECT_FLOAT_EQ(xyz[2], 2.0f);
  EXPECT_FLOAT_EQ(xyz[3], 0.01f);
  CloudFilter f;
  f.max_z = 1.5;  // every point is at z = 2
  ASSERT_EQ(cloudToMap(c, T, f, &xyz, &stats), "");
  EXPECT_EQ(stats.filtered, 7u);
  EXPECT_TRUE(xyz.empty());
}

TEST(CloudConversion, MalformedCloudsAreRefusedWithTheReason)
{
  std::vector<float> xyz;
  CloudStats stats;
  auto reason = [&](const sensor_msgs::PointCloud2& c) { return cloudToMap(c, RigidTransform(), CloudFilter(), &xyz, &stats); };

  sensor_msgs::PointCloud2 empty = cloud(4, 2);
  empty.width = 0;
  EXPECT_NE(reason(empty).find("empty"), std::string::npos);

  sensor_msgs::PointCloud2 no_z = cloud(4, 2);
  no_z.fields[2].name = "intensity";
  EXPECT_NE(reason(no_z).find("'z' is missing"), std::string::npos);

  sensor_msgs::PointCloud2 bad_type = cloud(4, 2);
  bad_type.fields[0].datatype = sensor_msgs::PointField::UINT16;
  EXPECT_NE(reason(bad_type).find("datatype"), std::string::npos);

  sensor_msgs::PointCloud2 outside = cloud(4, 2);
  outside.fields[2].offset = 14;
  EXPECT_NE(reason(outside).find("point_step"), std::string::npos);

  sensor_msgs::PointCloud2 short_row = cloud(4, 2);
  short_row.row_step = 10;
  EXPECT_NE(reason(short_row).find("row_step"), std::string::npos);

  sensor_msgs::PointCloud2 short_data = cloud(4, 2);
  short_data.data.resize(short_data.data.size() - 1);
  EXPECT_NE(reason(short_data).find("bytes"), std::string::npos);

  sensor_msgs::PointCloud2 all_nan = cloud(3, 1);
  sensor_msgs::PointCloud2Iterator<float> z(all_nan, "z");
  for (int i = 0; i < 3; ++i, ++z)
    *z = INFINITY;
  EXPECT_NE(reason(all_nan).find("no finite point"), std::string::npos);
}

TEST(CloudConversion, ReadsFloat64Fields)
{
  sensor_msgs::PointCloud2 c;
  c.height = 1;
  c.width = 2;
  sensor_msgs::PointCloud2Modifier m(c);
  m.setPointCloud2Fields(3, "x", 1, sensor_msgs::PointField::FLOAT64, "y", 1, sensor_msgs::PointField::FLOAT64,
                         "z", 1, sensor_msgs::PointField::FLOAT64);
  m.resize(2);
  const double pts[6] = { 1.0, 2.0, 3.0, 4.0, 5.0, 6.0 };
  for (int i = 0; i < 2; ++i)
    std::memcpy(&c.data[i * c.point_step], &pts[3 * i], 24);
  std::vector<float> xyz;
  CloudStats stats;
  ASSERT_EQ(cloudToMap(c, RigidTransform(), CloudFilter(), &xyz, &stats), "");
  ASSERT_EQ(xyz.size(), 6u);
  EXPECT_FLOAT_EQ(xyz[4], 5.0f);
}

TEST(CloudConversion, RigidTransformOfATransformMessage)
{
  geometry_msgs::Transform t;
  tf2::Quaternion q;
  q.setRPY(0.0, 0.0, M_PI / 2.0);  // yaw 90 deg: x_map = -y, y_map = x
  t.rotation.x = q.x();
  t.rotation.y = q.y();
  t.rotation.z = q.z();
  t.rotation.w = q.w();
  t.translation.x = 1.0;
  t.translation.y = 2.0;
  t.translation.z = 3.0;
  RigidTransform T;
  std::string why;
  ASSERT_TRUE(toRigidTransform(t, &T, &why)) << why;
  const float expected[9] = { 0, -1, 0, 1, 0, 0, 0, 0, 1 };
  for (int k = 0; k < 9; ++k)
    EXPECT_NEAR(T.r[k], expected[k], 1e-6) << k;
  EXPECT_FLOAT_EQ(T.t[0], 1.0f);
  EXPECT_FLOAT_EQ(T.t[2], 3.0f);
  t.rotation = geometry_msgs::Quaternion();  // x = y = z = w = 0
  EXPECT_FALSE(toRigidTransform(t, &T, &why));
  EXPECT_NE(why.find("zero"), std::string::npos);
}

// A cloud read in place (x y z rgb floats) and the same points converted (x y z doubles) give the
// same map, the same points kept.
TEST(CloudConversion, InsertCloudInPlaceOrConvertedGivesTheSameMap)
{
  sensor_msgs::PointCloud2 dense = cloud(20, 10);
  sensor_msgs::PointCloud2 wide;
  wide.height = 10;
  wide.width = 20;
  sensor_msgs::PointCloud2Modifier m(wide);
  m.setPointCloud2Fields(3, "x", 1, sensor_msgs::PointField::FLOAT64, "y", 1, sensor_msgs::PointField::FLOAT64,
                         "z", 1, sensor_msgs::PointField::FLOAT64);
  m.resize(200);
  wide.height = 10;
  wide.width = 20;
  wide.row_step = wide.point_step * 20;
  sensor_msgs::PointCloud2Iterator<float> x(dense, "x"), z(dense, "z");
  for (int i = 0; i < 200; ++i, ++x, ++z)
  {
    *z = 1.0f + 0.01f * i;
    if (i == 7)
      *x = NAN;
    const double p[3] = { *x, 0.0, *z };
    std::memcpy(&wide.data[i * wide.point_step], p, sizeof(p));
  }
  RigidTransform T;
  T.t[2] = 1.0f;
  CloudFilter filter;
  filter.max_z = 3.505;  // map z = 2 .. 3.99: the 49 points above 3.5 m are filtered
  std::vector<float> buffer;
  octomap::OcTree a(0.05), b(0.05);
  ScanInserter inserter;
  std::size_t kept_a = 0, kept_b = 0;
  ASSERT_TRUE(orchard_plumbing::checkCloud(dense).empty());
  EXPECT_EQ(insertCloud(dense, T, filter, &inserter, &a, &buffer, &kept_a), "");
  EXPECT_TRUE(buffer.empty());  // read in place
  ASSERT_TRUE(orchard_plumbing::checkCloud(wide).empty());
  EXPECT_EQ(insertCloud(wide, T, filter, &inserter, &b, &buffer, &kept_b), "");
  EXPECT_EQ(buffer.size(), 3 * kept_b);
  EXPECT_EQ(kept_a, 150u);  // 200 - 1 NaN - 49 filtered
  EXPECT_EQ(kept_b, kept_a);
  ASSERT_GT(a.size(), 0u);
  EXPECT_EQ(a.size(), b.size());
  for (auto it = a.begin_leafs(); it != a.end_leafs(); ++it)
  {
    const octomap::OcTreeNode* n = b.search(it.getKey());
    ASSERT_NE(n, nullptr);
    EXPECT_FLOAT_EQ(n->getLogOdds(), it->getLogOdds());
  }
  // Every point NaN: the reason says so, nothing is inserted.
  sensor_msgs::PointCloud2 blank = cloud(3, 1);
  sensor_msgs::PointCloud2Iterator<float> bz(blank, "z");
  for (int i = 0; i < 3; ++i, ++bz)
    *bz = NAN;
  octomap::OcTree c(0.05);
  EXPECT_EQ(insertCloud(blank, T, filter, &inserter, &c, &buffer, &kept_a),
            "no finite point among 3 (every point is NaN or Inf)");
  EXPECT_EQ(c.size(), 0u);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
