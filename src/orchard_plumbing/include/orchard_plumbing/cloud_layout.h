// The organized x y z rgb cloud of realsense-ros's /camera/depth/color/points (and the
// simulator's): four FLOAT32 fields at offsets 0, 4, 8, 12, point_step 16, zero-filled data.
// Built with sensor_msgs' PointCloud2Modifier, for the tests and benchmarks that make such clouds.
#pragma once

#include <cstdint>

#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>

namespace orchard_plumbing
{
inline sensor_msgs::PointCloud2 xyzRgbCloud(std::uint32_t width, std::uint32_t height)
{
  sensor_msgs::PointCloud2 cloud;
  sensor_msgs::PointCloud2Modifier modifier(cloud);
  modifier.setPointCloud2Fields(4, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1,
                                sensor_msgs::PointField::FLOAT32, "z", 1, sensor_msgs::PointField::FLOAT32,
                                "rgb", 1, sensor_msgs::PointField::FLOAT32);
  modifier.resize(static_cast<std::size_t>(width) * height);  // zero-filled, one row
  cloud.height = height;
  cloud.width = width;
  cloud.row_step = cloud.point_step * width;
  return cloud;
}

}  // namespace orchard_plumbing
