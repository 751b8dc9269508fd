// Depth image + CameraInfo -> points in the image's optical frame, for every package: the
// intrinsics come from ROS's own image_geometry::PinholeCameraModel (binning and ROI applied), the
// depth image is validated first (encoding, byte order, step, size, and its size against the
// camera's). Header-only; link image_geometry (orchard_plumbing's catkin dependency).
//
// depth_image_proc::convert is not used: it fixes 16-bit depth at 1 mm per unit and writes a
// PointCloud2, where callers here need a configurable scale, a [min, max] depth window and their
// own point type.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <image_geometry/pinhole_camera_model.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>

namespace orchard_plumbing
{
struct DepthWindow
{
  double scale = 0.001;  // m per unit of a 16-bit image (realsense-ros: mm); 32FC1 is in m
  double min = 0.0;      // m: nearer depth is invalid
  double max = std::numeric_limits<double>::infinity();  // m: farther depth is invalid
};

namespace detail
{
inline bool depthHostIsBigEndian()
{
  const std::uint16_t one = 1;
  return *reinterpret_cast<const std::uint8_t*>(&one) == 0;
}
}  // namespace detail

// "" when `depth` can be read: 16UC1 / mono16 or 32FC1, this machine's byte order, step >= width
// * bytes per pixel, data >= step * height. Else the reason.
inline std::string checkDepthImage(const sensor_msgs::Image& depth)
{
  namespace enc = sensor_msgs::image_encodings;
  if (static_cast<std::uint64_t>(depth.width) * depth.height == 0)
    return "empty depth image (" + std::to_string(depth.width) + " x " + std::to_string(depth.height) + ")";
  const bool u16 = depth.encoding == enc::TYPE_16UC1 || depth.encoding == enc::MONO16;
  if (!u16 && depth.encoding != enc::TYPE_32FC1)
    return "depth encoding '" + depth.encoding + "' is not 16UC1, mono16 or 32FC1";
  if (static_cast<bool>(depth.is_bigendian) != detail::depthHostIsBigEndian())
    return "depth byte order differs from this machine's";
  const std::uint64_t bytes_per_pixel = u16 ? 2 : 4;
  if (static_cast<std::uint64_t>(depth.step) < depth.width * bytes_per_pixel)
    return "depth step " + std::to_string(depth.step) + " < width " + std::to_string(depth.width) + " * " +
           std::to_string(bytes_per_pixel);
  const std::uint64_t need = static_cast<std::uint64_t>(depth.step) * depth.height;
  if (depth.data.size() < need)
    return "depth data size " + std::to_string(depth.data.size()) + " < step * height = " + std::to_string(need);
  return "";
}

// Fills *model from `info` and checks that it fits `depth` (size after binning / ROI, a positive
// finite focal length, a finite principal point). "" or the reason.
inline std::string cameraModelFor(const sensor_msgs::Image& depth, const sensor_msgs::CameraInfo& info,
                                  image_geometry::PinholeCameraModel* model)
{
  try
  {
    model->fromCameraInfo(info);
  }
  catch (const image_geometry::Exception& e)
  {
    return std::string("camera_info unusable: ") + e.what();
  }
  const cv::Size size = model->reducedResolution();
  if (static_cast<std::uint32_t>(size.width) != depth.width || static_cast<std::uint32_t>(size.height) != depth.height)
    return "camera_info is " + std::to_string(size.width) + "x" + std::to_string(size.height) + ", image " +
           std::to_string(depth.width) + "x" + std::to_string(depth.height);
  const cv::Matx33d& K = model->intrinsicMatrix();
  const double fx = K(0, 0), fy = K(1, 1), cx = K(0, 2), cy = K(1, 2);
  if (!(fx > 0.0) || !(fy > 0.0) || !std::isfinite(fx) || !std::isfinite(fy) || !std::isfinite(cx) ||
      !std::isfinite(cy))
    return "camera_info K has no valid focal length";
  return "";
}

// Back-projects every pixel of a checked `depth` (checkDepthImage, cameraModelFor) with K of
// `model`: calls point(index, x, y, z) for a valid depth, invalid(index) for depth 0, NaN, or
// outside the window; index = row * width + col. Returns the number of valid points.
template <typename PointFn, typename InvalidFn>
std::size_t depthToPoints(const sensor_msgs::Image& depth, const image_geometry::PinholeCameraModel& model,
                          const DepthWindow& window, PointFn point, InvalidFn invalid)
{
  namespace enc = sensor_msgs::image_encodings;
  const bool u16 = depth.encoding == enc::TYPE_16UC1 || depth.encoding == enc::MONO16;
  const cv::Matx33d& K = model.intrinsicMatrix();
  const double fx = K(0, 0), fy = K(1, 1), cx = K(0, 2), cy = K(1, 2);
  // One ray per column, one per row: x = (u - cx) / fx * z, y = (v - cy) / fy * z.
  std::vector<float> ray_x(depth.width);
  for (std::uint32_t c = 0; c < depth.width; ++c)
    ray_x[c] = static_cast<float>((c - cx) / fx);
  std::size_t valid = 0;
  for (std::uint32_t r = 0; r < depth.height; ++r)
  {
    const float ray_y = static_cast<float>((r - cy) / fy);
    const std::uint8_t* row = depth.data.data() + static_cast<std::size_t>(r) * depth.step;
    const std::size_t first = static_cast<std::size_t>(r) * depth.width;
    for (std::uint32_t c = 0; c < depth.width; ++c)
    {
      float z;
      if (u16)
      {
        std::uint16_t v;
        std::memcpy(&v, row + 2 * c, 2);
        z = static_cast<float>(v * window.scale);
      }
      else
      {
        std::memcpy(&z, row + 4 * c, 4);
      }
      if (!(z > 0.0f) || !std::isfinite(z) || z < window.min || z > window.max)
      {
        invalid(first + c);
      }
      else
      {
        point(first + c, ray_x[c] * z, ray_y * z, z);
        ++valid;
      }
    }
  }
  return valid;
}

}  // namespace orchard_plumbing
