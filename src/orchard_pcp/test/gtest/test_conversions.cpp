// Message conversions without a master: PointCloud2 and depth image in, detections out.
#include <gtest/gtest.h>
#include <sensor_msgs/PointField.h>
#include <sensor_msgs/image_encodings.h>

#include <cstring>

#include "orchard_pcp/ros/conversions.h"

using namespace orchard_pcp;
using sensor_msgs::PointField;

namespace {

// Organized x y z rgb cloud like the simulator's (point_step 16).
sensor_msgs::PointCloud2 makeCloud(std::uint32_t w, std::uint32_t h) {
  sensor_msgs::PointCloud2 m;
  m.header.frame_id = "camera_depth_optical_frame";
  m.width = w;
  m.height = h;
  const char* names[4] = {"x", "y", "z", "rgb"};
  for (int k = 0; k < 4; ++k) {
    PointField f;
    f.name = names[k];
    f.offset = 4 * k;
    f.datatype = PointField::FLOAT32;
    f.count = 1;
    m.fields.push_back(f);
  }
  m.point_step = 16;
  m.row_step = 16 * w;
  m.data.resize(m.row_step * h);
  for (std::uint32_t i = 0; i < w * h; ++i) {
    const float v[4] = {0.01f * i, 0.02f * i, 1.0f + 0.001f * i, 0.0f};
    std::memcpy(&m.data[16 * i], v, 16);
  }
  return m;
}

}  // namespace

TEST(ToCloud, KeepsTheOrganizedLayout) {
  const auto m = makeCloud(4, 3);
  Cloud c;
  std::string why;
  ASSERT_TRUE(conversions::toCloud(m, c, why)) << why;
  EXPECT_EQ(c.width, 4u);
  EXPECT_EQ(c.height, 3u);
  EXPECT_TRUE(c.isOrganized());
  EXPECT_FLOAT_EQ(c.at(1, 2).x, 0.01f * 9);
  EXPECT_FLOAT_EQ(c.at(1, 2).z, 1.0f + 0.001f * 9);
  EXPECT_EQ(c.header.frame_id, "camera_depth_optical_frame");
}

TEST(ToCloud, ReadsPaddedRowsAndDoubleFields) {
  sensor_msgs::PointCloud2 m;
  m.width = 2;
  m.height = 2;
  const char* names[3] = {"z", "x", "y"};  // any order, any offsets
  for (int k = 0; k < 3; ++k) {
    PointField f;
    f.name = names[k];
    f.offset = 8 * k;
    f.datatype = PointField::FLOAT64;
    f.count = 1;
    m.fields.push_back(f);
  }
  m.point_step = 24;
  m.row_step = 24 * 2 + 8;  // padding at the end of each row
  m.data.assign(m.row_step * 2, 0);
  const double p[3] = {3.0, 1.0, 2.0};  // z, x, y
  std::memcpy(&m.data[m.row_step + 24], p, 24);  // point (row 1, col 1)
  Cloud c;
  std::string why;
  ASSERT_TRUE(conversions::toCloud(m, c, why)) << why;
  EXPECT_FLOAT_EQ(c.at(1, 1).x, 1.0f);
  EXPECT_FLOAT_EQ(c.at(1, 1).y, 2.0f);
  EXPECT_FLOAT_EQ(c.at(1, 1).z, 3.0f);
}

TEST(ToCloud, MalformedCloudsAreRefusedWithTheReason) {
  Cloud c;
  std::string why;
  auto refused = [&](const sensor_msgs::PointCloud2& m) {
    return !conversions::toCloud(m, c, why) && !why.empty();
  };
  auto m = makeCloud(4, 3);
  m.fields.erase(m.fields.begin() + 2);  // no z
  EXPECT_TRUE(refused(m));
  EXPECT_NE(why.find("'z' is missing"), std::string::npos) << why;
  m = makeCloud(4, 3);
  m.row_step = 10;
  EXPECT_TRUE(refused(m));
  EXPECT_NE(why.find("row_step"), std::string::npos) << why;
  m = makeCloud(4, 3);
  m.data.resize(m.data.size() - 1);
  EXPECT_TRUE(refused(m));
  EXPECT_NE(why.find("data size"), std::string::npos) << why;
  m = makeCloud(4, 3);
  m.fields[0].datatype = PointField::UINT8;
  EXPECT_TRUE(refused(m));
  m = makeCloud(4, 3);
  m.fields[1].offset = 14;
  EXPECT_TRUE(refused(m));
  m = makeCloud(0, 3);
  EXPECT_TRUE(refused(m));
  EXPECT_NE(why.find("empty"), std::string::npos) << why;
  m = makeCloud(4, 3);
  m.is_bigendian = true;
  EXPECT_TRUE(refused(m));
  m = makeCloud(2, 2);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < 4; ++i) std::memcpy(&m.data[16 * i], &nan, 4);
  EXPECT_TRUE(refused(m));
  EXPECT_NE(why.find("no valid point"), std::string::npos) << why;
}

TEST(DepthToCloud, BackProjectsMillimetres) {
  sensor_msgs::Image img;
  img.header.frame_id = "camera_depth_optical_frame";
  img.width = 4;
  img.height = 3;
  img.encoding = sensor_msgs::image_encodings::TYPE_16UC1;
  img.step = 8;
  img.data.assign(24, 0);
  const std::uint16_t mm = 2000;
  std::memcpy(&img.data[1 * 8 + 3 * 2], &mm, 2);  // row 1, col 3
  sensor_msgs::CameraInfo info;
  info.width = 4;
  info.height = 3;
  info.K = {100.0, 0.0, 1.5, 0.0, 100.0, 1.0, 0.0, 0.0, 1.0};
  Cloud c;
  std::string why;
  ASSERT_TRUE(conversions::depthToCloud(img, info, 0.001, 0.1, 10.0, c, why)) << why;
  EXPECT_EQ(c.width, 4u);
  EXPECT_EQ(c.height, 3u);
  EXPECT_FLOAT_EQ(c.at(3, 1).z, 2.0f);
  EXPECT_FLOAT_EQ(c.at(3, 1).x, 2.0f * 1.5f / 100.0f);
  EXPECT_FLOAT_EQ(c.at(3, 1).y, 0.0f);
  EXPECT_FALSE(std::isfinite(c.at(0, 0).z));
  // 32FC1 in metres.
  img.encoding = sensor_msgs::image_encodings::TYPE_32FC1;
  img.step = 16;
  img.data.assign(48, 0);
  const float m = 1.5f;
  std::memcpy(&img.data[2 * 16 + 0], &m, 4);
  ASSERT_TRUE(conversions::depthToCloud(img, info, 0.001, 0.1, 10.0, c, why)) << why;
  EXPECT_FLOAT_EQ(c.at(0, 2).z, 1.5f);
  // Refused: a camera_info of another size, no focal length, an unknown encoding.
  info.width = 5;
  EXPECT_FALSE(conversions::depthToCloud(img, info, 0.001, 0.1, 10.0, c, why));
  info.width = 4;
  info.K[0] = 0.0;
  EXPECT_FALSE(conversions::depthToCloud(img, info, 0.001, 0.1, 10.0, c, why));
  info.K[0] = 100.0;
  img.encoding = "rgb8";
  EXPECT_FALSE(conversions::depthToCloud(img, info, 0.001, 0.1, 10.0, c, why));
}

TEST(Detections, AcceptedClustersOnlyInTheTargetFrame) {
  Result r;
  r.objects.reset(new Cloud);
  TreeCluster a;
  a.status = ClusterStatus::kAccepted;
  a.height = 2.0;
  a.stem = Eigen::Vector3f(0.5f, 1.0f, 2.0f);
  a.point_count = 900;
  a.trunk_diameter = std::numeric_limits<double>::quiet_NaN();
  a.crown_width = 0.8;
  TreeCluster b = a;
  b.status = ClusterStatus::kPartial;
  r.clusters = {a, b};
  std_msgs::Header h;
  h.frame_id = "camera_depth_optical_frame";
  auto msg = conversions::toDetections(r, h, 0.05);
  ASSERT_EQ(msg.detections.size(), 1u);
  EXPECT_EQ(msg.detections[0].method, "pcp");
  EXPECT_DOUBLE_EQ(msg.detections[0].height, 2.0);
  EXPECT_TRUE(std::isnan(msg.detections[0].trunk_diameter));
  EXPECT_NEAR(msg.detections[0].width, 0.8, 1e-6);
  EXPECT_EQ(msg.detections[0].point_count, 900u);
  EXPECT_EQ(msg.detections[0].tree_id, -1);
  EXPECT_DOUBLE_EQ(msg.processing_time, 0.05);
  const Eigen::Isometry3d T(Eigen::Translation3d(10, 0, 0));
  h.frame_id = "map";
  msg = conversions::toDetections(r, h, 0.05, &T);
  EXPECT_NEAR(msg.detections[0].position.x, 10.5, 1e-6);
  const auto markers = conversions::toMarkers(r, h, 250, 1.0);
  EXPECT_EQ(markers.markers.size(), 1u + 2u * 2u);  // clear + (box, label) per cluster
  // A stem measured alone goes out only on request, with its diameter and no height or width.
  r.clusters[1].trunk_view = true;
  r.clusters[1].trunk_diameter = 0.07;
  EXPECT_EQ(conversions::toDetections(r, h, 0.05).detections.size(), 1u);
  msg = conversions::toDetections(r, h, 0.05, nullptr, true);
  ASSERT_EQ(msg.detections.size(), 2u);
  EXPECT_TRUE(std::isnan(msg.detections[1].height));
  EXPECT_TRUE(std::isnan(msg.detections[1].width));
  EXPECT_DOUBLE_EQ(msg.detections[1].trunk_diameter, 0.07);
}

TEST(DebugClouds, RoundTrip) {
  Cloud c;
  c.push_back(Point(1, 2, 3));
  c.push_back(Point(4, 5, 6));
  std_msgs::Header h;
  sensor_msgs::PointCloud2 m;
  conversions::toMsg(c, h, m);
  Cloud back;
  std::string why;
  ASSERT_TRUE(conversions::toCloud(m, back, why)) << why;
  ASSERT_EQ(back.size(), 2u);
  EXPECT_FLOAT_EQ(back[1].y, 5.0f);
}
