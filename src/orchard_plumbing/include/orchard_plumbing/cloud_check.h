// sensor_msgs/PointCloud2 validation, one for every package: is the message what its definition
// promises (data holds row_step * height bytes, each row holds width points of point_step bytes,
// x, y and z are single float fields inside a point, the machine's byte order)? Header-only and
// master-free, so readers and their tests call it directly.
#pragma once

#include <cstdint>
#include <string>

#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/PointField.h>

namespace orchard_plumbing
{
// Where x, y and z live inside one point (fields[k] for k = x, y, z).
struct XyzField
{
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;  // sensor_msgs::PointField::FLOAT32 or FLOAT64
  bool found = false;
};

struct XyzLayout
{
  XyzField field[3];

  bool allFloat32() const
  {
    for (const XyzField& f : field)
      if (f.datatype != sensor_msgs::PointField::FLOAT32)
        return false;
    return true;
  }
  // x, y, z are consecutive floats: one 12-byte copy reads a point.
  bool packedFloat32() const
  {
    return allFloat32() && field[1].offset == field[0].offset + 4 && field[2].offset == field[0].offset + 8;
  }
};

namespace detail
{
inline bool hostIsBigEndian()
{
  const std::uint16_t one = 1;
  return *reinterpret_cast<const std::uint8_t*>(&one) == 0;
}

inline std::uint64_t floatFieldSize(std::uint8_t datatype)
{
  return datatype == sensor_msgs::PointField::FLOAT32 ? 4 : datatype == sensor_msgs::PointField::FLOAT64 ? 8 : 0;
}
}  // namespace detail

// The x, y, z fields of `cloud` and "" or, into *layout, what was found and the reason they are
// unusable: missing, repeated, not FLOAT32 / FLOAT64, count other than 1, outside point_step.
inline std::string findXyzFields(const sensor_msgs::PointCloud2& cloud, XyzLayout* layout)
{
  static const char* const kNames[3] = { "x", "y", "z" };
  *layout = XyzLayout();
  for (const sensor_msgs::PointField& f : cloud.fields)
    for (int k = 0; k < 3; ++k)
    {
      if (f.name != kNames[k])
        continue;
      const std::string name = std::string("field '") + kNames[k] + "'";
      XyzField& ref = layout->field[k];
      if (ref.found)
        return name + " appears twice";
      ref.found = true;
      ref.offset = f.offset;
      ref.datatype = f.datatype;
      const std::uint64_t size = detail::floatFieldSize(f.datatype);
      if (size == 0)
        return name + " has datatype " + std::to_string(f.datatype) + ", not FLOAT32 (7) or FLOAT64 (8)";
      if (f.count != 1)
        return name + " has count " + std::to_string(f.count) + ", not 1";
      if (static_cast<std::uint64_t>(f.offset) + size > cloud.point_step)
        return name + " at offset " + std::to_string(f.offset) + " does not fit in point_step " +
               std::to_string(cloud.point_step);
    }
  for (int k = 0; k < 3; ++k)
    if (!layout->field[k].found)
      return std::string("field '") + kNames[k] + "' is missing";
  return "";
}

// "" when `cloud` can be read as x, y, z points, else the reason naming the problem. Products are
// computed in 64 bits, so no size overflows.
inline std::string checkCloud(const sensor_msgs::PointCloud2& cloud, XyzLayout* layout_out = nullptr)
{
  XyzLayout layout;
  const std::uint64_t points = static_cast<std::uint64_t>(cloud.width) * cloud.height;
  if (points == 0)
    return "empty cloud (width " + std::to_string(cloud.width) + ", height " + std::to_string(cloud.height) + ")";
  if (cloud.point_step == 0)
    return "point_step is 0";
  if (static_cast<bool>(cloud.is_bigendian) != detail::hostIsBigEndian())
    return "byte order of the data differs from this machine's";
  const std::string bad_field = findXyzFields(cloud, &layout);
  if (!bad_field.empty())
    return bad_field;
  const std::uint64_t row_bytes = static_cast<std::uint64_t>(cloud.width) * cloud.point_step;
  if (cloud.row_step < row_bytes)
    return "row_step " + std::to_string(cloud.row_step) + " < width " + std::to_string(cloud.width) +
           " * point_step " + std::to_string(cloud.point_step) + " = " + std::to_string(row_bytes);
  const std::uint64_t data_bytes = static_cast<std::uint64_t>(cloud.row_step) * cloud.height;
  if (cloud.data.size() != data_bytes)
    return "data size " + std::to_string(cloud.data.size()) + " bytes != row_step * height = " +
           std::to_string(data_bytes) + " bytes";
  if (layout_out)
    *layout_out = layout;
  return "";
}

}  // namespace orchard_plumbing
