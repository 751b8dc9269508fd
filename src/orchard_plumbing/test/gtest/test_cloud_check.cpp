// checkCloud: what sensor_msgs/PointCloud2's definition promises, and each violation named.
#include <gtest/gtest.h>

#include "orchard_plumbing/cloud_check.h"
#include "orchard_plumbing/cloud_layout.h"

namespace orchard_plumbing
{
namespace
{
sensor_msgs::PointCloud2 cloud(std::uint32_t width, std::uint32_t height)
{
  return xyzRgbCloud(width, height);
}

bool mentions(const std::string& reason, const std::string& word)
{
  return reason.find(word) != std::string::npos;
}
}  // namespace

TEST(CheckCloud, AcceptsAWellFormedCloudAndReportsTheLayout)
{
  XyzLayout layout;
  EXPECT_EQ(checkCloud(cloud(4, 3), &layout), "");
  EXPECT_TRUE(layout.packedFloat32());
  EXPECT_EQ(layout.field[2].offset, 8u);
}

TEST(CheckCloud, AcceptsPaddedRowsAndDoubleFields)
{
  sensor_msgs::PointCloud2 m = cloud(2, 2);
  for (auto& f : m.fields)
  {
    f.datatype = sensor_msgs::PointField::FLOAT64;
    f.offset *= 2;
  }
  m.fields.pop_back();
  m.point_step = 24;
  m.row_step = 24 * 2 + 8;
  m.data.resize(m.row_step * 2);
  XyzLayout layout;
  EXPECT_EQ(checkCloud(m, &layout), "");
  EXPECT_FALSE(layout.allFloat32());
}

TEST(CheckCloud, DataMustHoldExactlyRowStepTimesHeight)
{
  sensor_msgs::PointCloud2 m = cloud(4, 3);
  m.data.resize(m.data.size() - 1);
  EXPECT_TRUE(mentions(checkCloud(m), "data size")) << checkCloud(m);
  m = cloud(4, 3);
  m.data.resize(m.data.size() + 1);
  EXPECT_TRUE(mentions(checkCloud(m), "data size")) << checkCloud(m);
}

TEST(CheckCloud, NamesEachProblem)
{
  sensor_msgs::PointCloud2 m = cloud(0, 3);
  EXPECT_TRUE(mentions(checkCloud(m), "empty"));
  m = cloud(4, 3);
  m.row_step = 10;
  EXPECT_TRUE(mentions(checkCloud(m), "row_step"));
  m = cloud(4, 3);
  m.fields.erase(m.fields.begin() + 2);
  EXPECT_TRUE(mentions(checkCloud(m), "'z' is missing"));
  m = cloud(4, 3);
  m.fields[0].datatype = sensor_msgs::PointField::UINT16;
  EXPECT_TRUE(mentions(checkCloud(m), "datatype"));
  m = cloud(4, 3);
  m.fields[1].offset = 14;
  EXPECT_TRUE(mentions(checkCloud(m), "point_step"));
  m = cloud(4, 3);
  m.fields.push_back(m.fields[0]);
  EXPECT_TRUE(mentions(checkCloud(m), "twice"));
  m = cloud(4, 3);
  m.fields[2].count = 0;
  EXPECT_TRUE(mentions(checkCloud(m), "count"));
  m = cloud(4, 3);
  m.point_step = 0;
  EXPECT_TRUE(mentions(checkCloud(m), "point_step"));
  m = cloud(4, 3);
  m.is_bigendian = !m.is_bigendian;
  EXPECT_TRUE(mentions(checkCloud(m), "byte order"));
}

TEST(CheckCloud, HugeDimensionsDoNotOverflow)
{
  sensor_msgs::PointCloud2 m = cloud(4, 3);
  m.width = 0xFFFFFFFFu;
  m.height = 0xFFFFFFFFu;
  m.row_step = 0xFFFFFFFFu;
  EXPECT_FALSE(checkCloud(m).empty());
  m = cloud(4, 3);
  m.point_step = 0x80000000u;  // width * point_step > 2^32
  m.row_step = 0;
  EXPECT_TRUE(mentions(checkCloud(m), "row_step")) << checkCloud(m);
}

}  // namespace orchard_plumbing
