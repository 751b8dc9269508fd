#include "orchard_mapping/cloud_conversion.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>

namespace orchard_mapping
{
namespace
{
struct FieldInfo
{
  int offset = -1;
  int datatype = 0;
};

bool hostIsBigEndian()
{
  const std::uint16_t probe = 1;
  unsigned char first;
  std::memcpy(&first, &probe, 1);
  return first == 0;
}

template <typename T>
inline float readAs(const std::uint8_t* p)
{
  T v;
  std::memcpy(&v, p, sizeof(T));
  return static_cast<float>(v);
}
}  // namespace

static std::string findFields(const sensor_msgs::PointCloud2& cloud, FieldInfo f[3])
{
  const char* names[3] = { "x", "y", "z" };
  for (int k = 0; k < 3; ++k)
  {
    for (const auto& field : cloud.fields)
      if (field.name == names[k])
      {
        f[k].offset = static_cast<int>(field.offset);
        f[k].datatype = field.datatype;
        if (field.count < 1)
          return std::string("field '") + names[k] + "' has count 0";
      }
    if (f[k].offset < 0)
      return std::string("field '") + names[k] + "' is missing";
    const int size = f[k].datatype == sensor_msgs::PointField::FLOAT32 ? 4 :
                     f[k].datatype == sensor_msgs::PointField::FLOAT64 ? 8 : 0;
    if (size == 0)
    {
      std::ostringstream s;
      s << "field '" << names[k] << "' has datatype " << f[k].datatype << ", not FLOAT32 (7) or FLOAT64 (8)";
      return s.str();
    }
    if (static_cast<std::size_t>(f[k].offset) + size > cloud.point_step)
    {
      std::ostringstream s;
      s << "field '" << names[k] << "' at offset " << f[k].offset << " does not fit in point_step "
        << cloud.point_step;
      return s.str();
    }
  }
  return "";
}

std::string checkCloud(const sensor_msgs::PointCloud2& cloud)
{
  if (static_cast<std::size_t>(cloud.width) * cloud.height == 0)
  {
    std::ostringstream s;
    s << "empty cloud (" << cloud.width << " x " << cloud.height << " points)";
    return s.str();
  }
  FieldInfo f[3];
  std::string error = findFields(cloud, f);
  if (!error.empty())
    return error;
  if (static_cast<std::size_t>(cloud.row_step) < static_cast<std::size_t>(cloud.width) * cloud.point_step)
  {
    std::ostringstream s;
    s << "row_step " << cloud.row_step << " < width " << cloud.width << " * point_step " << cloud.point_step;
    return s.str();
  }
  const std::size_t need = static_cast<std::size_t>(cloud.row_step) * cloud.height;
  if (cloud.data.size() < need)
  {
    std::ostringstream s;
    s << "data holds " << cloud.data.size() << " bytes, row_step * height needs " << need;
    return s.str();
  }
  if (static_cast<bool>(cloud.is_bigendian) != hostIsBigEndian())
    return "byte order of the data differs from this machine's";
  return "";
}

bool denseFloatXYZ(const sensor_msgs::PointCloud2& cloud, const float** xyz, std::size_t* stride)
{
  FieldInfo f[3];
  if (!findFields(cloud, f).empty())
    return false;
  for (int k = 0; k < 3; ++k)
    if (f[k].datatype != sensor_msgs::PointField::FLOAT32 || f[k].offset != f[0].offset + 4 * k)
      return false;
  if (cloud.point_step % 4 != 0 || f[0].offset % 4 != 0 ||
      static_cast<std::size_t>(cloud.row_step) != static_cast<std::size_t>(cloud.width) * cloud.point_step)
    return false;
  *xyz = reinterpret_cast<const float*>(cloud.data.data() + f[0].offset);
  *stride = cloud.point_step / 4;
  return true;
}

std::string cloudToMap(const sensor_msgs::PointCloud2& cloud, const RigidTransform& T, const CloudFilter& filter,
                       std::vector<float>* xyz, CloudStats* stats)
{
  *stats = CloudStats();
  xyz->clear();
  std::string error = checkCloud(cloud);
  if (!error.empty())
    return error;
  FieldInfo f[3];
  findFields(cloud, f);
  stats->points = static_cast<std::size_t>(cloud.width) * cloud.height;
  xyz->resize(3 * stats->points);
  float* out = xyz->data();
  const bool all_float = f[0].datatype == sensor_msgs::PointField::FLOAT32 &&
                         f[1].datatype == sensor_msgs::PointField::FLOAT32 &&
                         f[2].datatype == sensor_msgs::PointField::FLOAT32;
  const float min_z = static_cast<float>(std::max(filter.min_z, -1e30)),
              max_z = static_cast<float>(std::min(filter.max_z, 1e30));
  for (std::size_t row = 0; row < cloud.height; ++row)
  {
    const std::uint8_t* p = cloud.data.data() + row * cloud.row_step;
    for (std::size_t col = 0; col < cloud.width; ++col, p += cloud.point_step)
    {
      float x, y, z;
      if (all_float)
      {
        std::memcpy(&x, p + f[0].offset, 4);
        std::memcpy(&y, p + f[1].offset, 4);
        std::memcpy(&z, p + f[2].offset, 4);
      }
      else
      {
        x = f[0].datatype == sensor_msgs::PointField::FLOAT32 ? readAs<float>(p + f[0].offset) : readAs<double>(p + f[0].offset);
        y = f[1].datatype == sensor_msgs::PointField::FLOAT32 ? readAs<float>(p + f[1].offset) : readAs<double>(p + f[1].offset);
        z = f[2].datatype == sensor_msgs::PointField::FLOAT32 ? readAs<float>(p + f[2].offset) : readAs<double>(p + f[2].offset);
      }
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
      {
        ++stats->nonfinite;
        continue;
      }
      const float mz = T.r[6] * x + T.r[7] * y + T.r[8] * z + T.t[2];
      if (mz < min_z || mz > max_z)
      {
        ++stats->filtered;
        continue;
      }
      out[0] = T.r[0] * x + T.r[1] * y + T.r[2] * z + T.t[0];
      out[1] = T.r[3] * x + T.r[4] * y + T.r[5] * z + T.t[1];
      out[2] = mz;
      out += 3;
    }
  }
  xyz->resize(static_cast<std::size_t>(out - xyz->data()));
  stats->kept = xyz->size() / 3;
  if (stats->nonfinite == stats->points)
  {
    std::ostringstream s;
    s << "no finite point among " << stats->points << " (every point is NaN or Inf)";
    return s.str();
  }
  return "";
}

}  // namespace orchard_mapping
