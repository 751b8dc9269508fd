#include "orchard_mapping/cloud_conversion.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>

#include <tf2/LinearMath/Matrix3x3.h>

#include <orchard_plumbing/cloud_check.h>
#include <orchard_plumbing/rotation.h>

namespace orchard_mapping
{
namespace
{
template <typename T>
inline float readAs(const std::uint8_t* p)
{
  T v;
  std::memcpy(&v, p, sizeof(T));
  return static_cast<float>(v);
}

inline float readField(const std::uint8_t* point, const orchard_plumbing::XyzField& f)
{
  return f.datatype == sensor_msgs::PointField::FLOAT32 ? readAs<float>(point + f.offset) :
                                                          readAs<double>(point + f.offset);
}
}  // namespace

bool denseFloatXYZ(const sensor_msgs::PointCloud2& cloud, const float** xyz, std::size_t* stride)
{
  orchard_plumbing::XyzLayout layout;
  if (!orchard_plumbing::findXyzFields(cloud, &layout).empty() || !layout.packedFloat32())
    return false;
  const std::uint32_t x_offset = layout.field[0].offset;
  if (cloud.point_step % 4 != 0 || x_offset % 4 != 0 ||
      static_cast<std::size_t>(cloud.row_step) != static_cast<std::size_t>(cloud.width) * cloud.point_step)
    return false;
  *xyz = reinterpret_cast<const float*>(cloud.data.data() + x_offset);
  *stride = cloud.point_step / 4;
  return true;
}

std::string cloudToMap(const sensor_msgs::PointCloud2& cloud, const RigidTransform& T, const CloudFilter& filter,
                       std::vector<float>* xyz, CloudStats* stats)
{
  *stats = CloudStats();
  xyz->clear();
  orchard_plumbing::XyzLayout layout;
  std::string error = orchard_plumbing::checkCloud(cloud, &layout);
  if (!error.empty())
    return error;
  const orchard_plumbing::XyzField* f = layout.field;
  stats->points = static_cast<std::size_t>(cloud.width) * cloud.height;
  xyz->resize(3 * stats->points);
  float* out = xyz->data();
  const bool all_float = layout.allFloat32();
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
        x = readField(p, f[0]);
        y = readField(p, f[1]);
        z = readField(p, f[2]);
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

bool toRigidTransform(const geometry_msgs::Transform& transform, RigidTransform* T, std::string* why)
{
  tf2::Matrix3x3 R;
  if (!orchard_plumbing::rotationMatrix(transform.rotation, &R, why))
    return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      T->r[3 * i + j] = static_cast<float>(R[i][j]);
  T->t[0] = static_cast<float>(transform.translation.x);
  T->t[1] = static_cast<float>(transform.translation.y);
  T->t[2] = static_cast<float>(transform.translation.z);
  return true;
}

std::string insertCloud(const sensor_msgs::PointCloud2& cloud, const RigidTransform& T, const CloudFilter& filter,
                        ScanInserter* inserter, octomap::OcTree* tree, std::vector<float>* buffer, std::size_t* kept)
{
  const float* data = nullptr;
  std::size_t stride = 0;
  if (denseFloatXYZ(cloud, &data, &stride))
  {
    // The usual case (realsense-ros, the simulator): read the floats in place, one pass.
    const float min_z = static_cast<float>(std::max(filter.min_z, -1e30));
    const float max_z = static_cast<float>(std::min(filter.max_z, 1e30));
    const std::size_t n = std::size_t(cloud.width) * cloud.height;
    InsertionStats is;
    if (n > 0)
      is = inserter->insert(*tree, data, n, stride, T, min_z, max_z);
    *kept = is.points - is.nonfinite - is.filtered;
    if (is.nonfinite == is.points)
      return "no finite point among " + std::to_string(is.points) + " (every point is NaN or Inf)";
    return "";
  }
  CloudStats cs;
  const std::string why = cloudToMap(cloud, T, filter, buffer, &cs);
  if (why.empty())
    inserter->insert(*tree, buffer->data(), buffer->size() / 3, 3, octomap::point3d(T.t[0], T.t[1], T.t[2]));
  *kept = cs.kept;
  return why;
}

}  // namespace orchard_mapping
