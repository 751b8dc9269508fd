// Depth image + CameraInfo -> points: the pinhole back-projection and each refusal named.
#include <algorithm>
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "orchard_plumbing/depth_to_points.h"

namespace orchard_plumbing
{
namespace
{
sensor_msgs::Image depthImage()
{
  sensor_msgs::Image img;
  img.width = 4;
  img.height = 3;
  img.encoding = sensor_msgs::image_encodings::TYPE_16UC1;
  img.step = 8;
  img.data.assign(24, 0);
  const std::uint16_t mm = 2000;
  std::memcpy(&img.data[1 * 8 + 3 * 2], &mm, 2);  // row 1, col 3
  return img;
}

sensor_msgs::CameraInfo cameraInfo()
{
  sensor_msgs::CameraInfo info;
  info.width = 4;
  info.height = 3;
  info.K = { 100.0, 0.0, 1.5, 0.0, 100.0, 1.0, 0.0, 0.0, 1.0 };
  return info;
}
}  // namespace

TEST(DepthToPoints, BackProjectsWithK)
{
  const sensor_msgs::Image img = depthImage();
  image_geometry::PinholeCameraModel model;
  ASSERT_EQ(checkDepthImage(img), "");
  ASSERT_EQ(cameraModelFor(img, cameraInfo(), &model), "");
  std::vector<float> xyz(3 * 12, -1.0f);
  std::size_t invalid = 0;
  const std::size_t valid = depthToPoints(
      img, model, DepthWindow(),
      [&](std::size_t i, float x, float y, float z) {
        xyz[3 * i] = x;
        xyz[3 * i + 1] = y;
        xyz[3 * i + 2] = z;
      },
      [&](std::size_t) { ++invalid; });
  EXPECT_EQ(valid, 1u);
  EXPECT_EQ(invalid, 11u);
  const std::size_t i = 1 * 4 + 3;
  EXPECT_FLOAT_EQ(xyz[3 * i + 2], 2.0f);
  EXPECT_FLOAT_EQ(xyz[3 * i], (3 - 1.5f) / 100.0f * 2.0f);
  EXPECT_FLOAT_EQ(xyz[3 * i + 1], 0.0f);
}

TEST(DepthToPoints, DepthWindowInvalidatesFarPoints)
{
  const sensor_msgs::Image img = depthImage();
  image_geometry::PinholeCameraModel model;
  ASSERT_EQ(cameraModelFor(img, cameraInfo(), &model), "");
  DepthWindow window;
  window.max = 1.5;
  EXPECT_EQ(depthToPoints(img, model, window, [](std::size_t, float, float, float) {}, [](std::size_t) {}), 0u);
}

TEST(DepthToPoints, RefusalsNameTheProblem)
{
  sensor_msgs::Image img = depthImage();
  img.encoding = "rgb8";
  EXPECT_NE(checkDepthImage(img).find("encoding"), std::string::npos);
  img = depthImage();
  img.step = 6;
  EXPECT_NE(checkDepthImage(img).find("step"), std::string::npos);
  img = depthImage();
  img.data.resize(10);
  EXPECT_NE(checkDepthImage(img).find("data size"), std::string::npos);
  img = depthImage();
  img.width = 0;
  EXPECT_NE(checkDepthImage(img).find("empty"), std::string::npos);

  image_geometry::PinholeCameraModel model;
  sensor_msgs::CameraInfo info = cameraInfo();
  info.width = 8;
  EXPECT_NE(cameraModelFor(depthImage(), info, &model).find("camera_info is 8x3"), std::string::npos);
  info = cameraInfo();
  info.K[0] = 0.0;
  EXPECT_NE(cameraModelFor(depthImage(), info, &model).find("focal length"), std::string::npos);
  info = cameraInfo();
  info.distortion_model = "equidistant";
  info.D = { 0.1, 0.0, 0.0, 0.0 };
  EXPECT_NE(cameraModelFor(depthImage(), info, &model).find("'equidistant'"), std::string::npos);
  info.distortion_model = "plumb_bob";
  info.D = { 0.1, std::nan(""), 0.0, 0.0, 0.0 };
  EXPECT_NE(cameraModelFor(depthImage(), info, &model).find("non-finite"), std::string::npos);
}

// A plane 2 m ahead seen through a D435i-like lens (plumb_bob): every back-projected point must
// project, with the same K and D, onto the pixel it came from. Pinhole rays miss by pixels at the
// corners.
TEST(DepthToPoints, DistortedPixelsFollowTheirUndistortedRays)
{
  const int w = 64, h = 48;
  sensor_msgs::Image img;
  img.width = w;
  img.height = h;
  img.encoding = sensor_msgs::image_encodings::TYPE_32FC1;
  img.step = 4 * w;
  img.data.resize(img.step * h);
  for (int i = 0; i < w * h; ++i)
  {
    const float z = 2.0f;
    std::memcpy(&img.data[4 * i], &z, 4);
  }
  sensor_msgs::CameraInfo info;
  info.width = w;
  info.height = h;
  info.distortion_model = "plumb_bob";
  info.D = { 0.14, -0.45, 0.001, -0.002, 0.40 };
  info.K = { 50.0, 0.0, 31.5, 0.0, 50.0, 23.5, 0.0, 0.0, 1.0 };
  image_geometry::PinholeCameraModel model;
  ASSERT_EQ(cameraModelFor(img, info, &model), "");
  ASSERT_TRUE(hasDistortion(model));
  std::vector<cv::Point3f> points(w * h);
  ASSERT_EQ(depthToPoints(img, model, DepthWindow(),
                          [&](std::size_t i, float x, float y, float z) { points[i] = cv::Point3f(x, y, z); },
                          [](std::size_t) {}),
            static_cast<std::size_t>(w * h));
  std::vector<cv::Point2f> projected;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Mat(model.intrinsicMatrix()),
                    model.distortionCoeffs(), projected);
  double worst = 0.0, pinhole_worst = 0.0;
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c)
    {
      const cv::Point2f& p = projected[r * w + c];
      worst = std::max(worst, static_cast<double>(std::hypot(p.x - c, p.y - r)));
      const cv::Point3f& q = points[r * w + c];
      const double u = 50.0 * q.x / q.z + 31.5, v = 50.0 * q.y / q.z + 23.5;
      pinhole_worst = std::max(pinhole_worst, std::hypot(u - c, v - r));
    }
  EXPECT_LT(worst, 1e-3);
  EXPECT_GT(pinhole_worst, 0.3);  // the rays are not the pinhole's: the lens moves corner pixels by ~0.5 px
  EXPECT_FLOAT_EQ(points[0].z, 2.0f);
}

}  // namespace orchard_plumbing
