// Depth image + CameraInfo -> points in the image's optical frame, for every package: the
// intrinsics come from ROS's own image_geometry::PinholeCameraModel (binning and ROI applied), the
// depth image is validated first (encoding, byte order, step, size, and its size against the
// camera's). A camera_info with lens distortion (plumb_bob or rational_polynomial, as realsense-ros
// gives the colour stream and so the depth aligned to it) back-projects each pixel along its
// undistorted ray (OpenCV's undistortPoints). Header-only; link image_geometry (orchard_plumbing's
// catkin dependency).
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
#include <opencv2/calib3d.hpp>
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

// x / z and y / z of every pixel's undistorted ray, row-major, for a camera with distortion.
// Why a per-thread cache: undistortPoints iterates per pixel (~10 ms at 640x480) and a stream's
// camera_info does not change from frame to frame.
struct UndistortedRays
{
  cv::Matx33d K;
  cv::Mat D;
  int width = 0, height = 0;
  std::vector<cv::Point2f> rays;
};

inline const std::vector<cv::Point2f>& undistortedRays(const image_geometry::PinholeCameraModel& model, int width,
                                                      int height)
{
  thread_local UndistortedRays cache;
  const cv::Matx33d& K = model.intrinsicMatrix();
  const cv::Mat_<double>& D = model.distortionCoeffs();
  const bool same = cache.width == width && cache.height == height && cache.K == K && cache.D.size() == D.size() &&
                    cv::norm(cache.D, D, cv::NORM_INF) == 0.0;
  if (!same)
  {
    std::vector<cv::Point2f> pixels;
    pixels.reserve(static_cast<std::size_t>(width) * height);
    for (int r = 0; r < height; ++r)
      for (int c = 0; c < width; ++c)
        pixels.emplace_back(static_cast<float>(c), static_cast<float>(r));
    cache.rays.clear();
    // Why the criteria: OpenCV's default 5 iterations leave ~0.1 px at the corners of a D435i image.
    cv::undistortPoints(pixels, cache.rays, cv::Mat(K), D, cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-9));
    cache.K = K;
    cache.D = D.clone();
    cache.width = width;
    cache.height = height;
  }
  return cache.rays;
}
}  // namespace detail

// True when `model` has a non-zero distortion coefficient (its raw pixels are not a pinhole's).
inline bool hasDistortion(const image_geometry::PinholeCameraModel& model)
{
  const cv::Mat_<double>& D = model.distortionCoeffs();
  return !D.empty() && cv::countNonZero(D != 0.0) > 0;
}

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
  if (hasDistortion(*model))
  {
    if (info.distortion_model != "plumb_bob" && info.distortion_model != "rational_polynomial")
      return "camera_info distortion model '" + info.distortion_model +
             "' with non-zero D is not supported (plumb_bob, rational_polynomial)";
    if (!cv::checkRange(model->distortionCoeffs()))
      return "camera_info D holds a non-finite coefficient";
  }
  return "";
}

// Back-projects every pixel of a checked `depth` (checkDepthImage, cameraModelFor) with K of
// `model` (and its distortion, where it has one: each pixel along its undistorted ray): calls
// point(index, x, y, z) for a valid depth, invalid(index) for depth 0, NaN, or outside the window;
// index = row * width + col. Returns the number of valid points.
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
  const std::vector<cv::Point2f>* rays =
      hasDistortion(model) ? &detail::undistortedRays(model, static_cast<int>(depth.width),
                                                      static_cast<int>(depth.height)) :
                             nullptr;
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
      else if (rays != nullptr)
      {
        const cv::Point2f& ray = (*rays)[first + c];
        point(first + c, ray.x * z, ray.y * z, z);
        ++valid;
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
