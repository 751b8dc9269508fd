// Fuzz test: thousands of random and corrupted PointCloud2 messages and depth images through the
// nodelet's conversion and the pipeline (both configurations). Nothing may crash or throw; every
// refusal has a reason; every accepted cloud is processed.
#include <gtest/gtest.h>
#include <sensor_msgs/PointField.h>
#include <sensor_msgs/image_encodings.h>

#include <cstring>
#include <random>

#include "orchard_pcp/pipeline.h"
#include "orchard_pcp/ros/conversions.h"

using namespace orchard_pcp;
using sensor_msgs::PointField;

namespace {

float randomValue(std::mt19937& rng) {
  std::uniform_int_distribution<int> kind(0, 19);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  switch (kind(rng)) {
    case 0:
      return std::numeric_limits<float>::quiet_NaN();
    case 1:
      return std::numeric_limits<float>::infinity();
    case 2:
      return -std::numeric_limits<float>::infinity();
    case 3:
      return 1e30f * u(rng);
    case 4:
      return 1e-40f;  // denormal
    case 5:
      return 0.0f;
    default:
      return u(rng);
  }
}

sensor_msgs::PointCloud2 randomCloud(std::mt19937& rng) {
  std::uniform_int_distribution<int> dim(0, 48), coin(0, 9), small(0, 40);
  sensor_msgs::PointCloud2 m;
  m.header.frame_id = "camera_depth_optical_frame";
  m.width = dim(rng);
  m.height = coin(rng) < 5 ? 1 : dim(rng);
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
  m.row_step = 16 * m.width;
  m.data.resize(static_cast<std::size_t>(m.row_step) * m.height);
  // Contents: random values, or a structured scene (plane + column), or degenerate points.
  const int content = coin(rng);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (std::size_t i = 0; i < static_cast<std::size_t>(m.width) * m.height; ++i) {
    float v[4] = {0, 0, 0, 0};
    if (content < 3) {
      for (int k = 0; k < 3; ++k) v[k] = randomValue(rng);
    } else if (content < 7) {
      const bool ground = (i % 3) != 0;
      v[0] = u(rng);
      v[1] = ground ? 1.0f + 0.01f * u(rng) : -1.0f + 2.0f * std::fabs(u(rng));
      v[2] = ground ? 2.0f + u(rng) : 2.5f + 0.05f * u(rng);
    } else if (content < 9) {
      v[0] = 0.1f;
      v[1] = 0.2f;
      v[2] = 2.0f;  // all identical
    } else {
      v[0] = 0.01f * static_cast<float>(i);
      v[1] = 0.0f;
      v[2] = 2.0f;  // collinear
    }
    std::memcpy(&m.data[16 * i], v, 16);
  }
  // Corruptions.
  const int corrupt = small(rng);
  switch (corrupt) {
    case 0:
      m.fields.erase(m.fields.begin() + (small(rng) % 3));
      break;
    case 1:
      m.fields[small(rng) % 3].datatype = static_cast<std::uint8_t>(small(rng) % 10);
      break;
    case 2:
      m.fields[small(rng) % 3].offset = static_cast<std::uint32_t>(small(rng));
      break;
    case 3:
      m.point_step = static_cast<std::uint32_t>(small(rng));
      break;
    case 4:
      m.row_step = static_cast<std::uint32_t>(small(rng) * 7);
      break;
    case 5:
      if (!m.data.empty()) m.data.resize(m.data.size() - 1 - (small(rng) % m.data.size()));
      break;
    case 6:
      m.data.resize(m.data.size() + 1 + small(rng));
      break;
    case 7:
      std::swap(m.width, m.height);
      break;
    case 8:
      m.width = 0xFFFFFFFFu;
      break;
    case 9:
      m.is_bigendian = !m.is_bigendian;
      break;
    case 10:
      m.fields.push_back(m.fields[0]);  // x twice
      break;
    case 11:
      m.fields[small(rng) % 3].count = static_cast<std::uint32_t>(small(rng));
      break;
    case 12:
      m.fields.clear();
      break;
    case 13:
      for (auto& b : m.data) b = static_cast<std::uint8_t>(rng());  // random bytes
      break;
    default:
      break;  // well formed
  }
  return m;
}

sensor_msgs::Image randomDepth(std::mt19937& rng, sensor_msgs::CameraInfo& info) {
  std::uniform_int_distribution<int> dim(0, 40), coin(0, 9);
  sensor_msgs::Image img;
  img.width = dim(rng);
  img.height = dim(rng);
  const char* encodings[4] = {"16UC1", "32FC1", "mono16", "rgb8"};
  img.encoding = encodings[coin(rng) % 4];
  const int bpp = img.encoding == "32FC1" ? 4 : 2;
  int step = static_cast<int>(img.width) * bpp;
  if (coin(rng) < 2) step += coin(rng);  // padded rows
  if (coin(rng) == 0) step -= 1;         // too short
  img.step = static_cast<std::uint32_t>(std::max(0, step));
  std::size_t size = static_cast<std::size_t>(img.step) * img.height;
  if (coin(rng) == 0 && size > 0) size -= 1;  // truncated
  img.data.resize(size);
  for (auto& b : img.data) b = static_cast<std::uint8_t>(rng());
  info.width = coin(rng) == 0 ? img.width + 1 : img.width;
  info.height = img.height;
  const double ks[5] = {0.0, -100.0, 300.0, std::numeric_limits<double>::quiet_NaN(), 1e12};
  info.K = {ks[coin(rng) % 5], 0.0, 10.0, 0.0, ks[coin(rng) % 5], 10.0, 0.0, 0.0, 1.0};
  if (coin(rng) < 6) info.K[0] = info.K[4] = 300.0;
  return img;
}

}  // namespace

TEST(Fuzz, RandomAndCorruptedCloudsNeverCrash) {
  std::mt19937 rng(12345);
  Config small;  // the paper's chain, smaller so thousands of clouds take seconds
  small.checks.min_points = 20;
  small.checks.min_height = 0.2;
  const Pipeline paper(small);
  Config fast_cfg = Config::fast();
  fast_cfg.checks.min_points = 20;
  const Pipeline fast(fast_cfg);
  int accepted = 0, refused = 0;
  for (int i = 0; i < 4000; ++i) {
    const sensor_msgs::PointCloud2 m = randomCloud(rng);
    Cloud c;
    std::string why;
    bool ok = false;
    ASSERT_NO_THROW(ok = conversions::toCloud(m, c, why)) << "cloud " << i;
    if (!ok) {
      ++refused;
      EXPECT_FALSE(why.empty());
      continue;
    }
    ++accepted;
    ASSERT_EQ(c.size(), static_cast<std::size_t>(m.width) * m.height);
    Result r;
    ASSERT_NO_THROW(r = fast.process(c)) << "cloud " << i;
    for (const auto& cl : r.clusters) ASSERT_LE(cl.point_count, c.size());
    if (i % 8 == 0) {
      ASSERT_NO_THROW(r = paper.process(c)) << "cloud " << i;
    }
  }
  EXPECT_GT(accepted, 1000);
  EXPECT_GT(refused, 1000);
}

TEST(Fuzz, RandomDepthImagesNeverCrash) {
  std::mt19937 rng(777);
  const Pipeline fast(Config::fast());
  int accepted = 0;
  for (int i = 0; i < 3000; ++i) {
    sensor_msgs::CameraInfo info;
    const sensor_msgs::Image img = randomDepth(rng, info);
    Cloud c;
    std::string why;
    bool ok = false;
    ASSERT_NO_THROW(ok = conversions::depthToCloud(img, info, 0.001, 0.1, 10.0, c, why)) << "image " << i;
    if (!ok) {
      EXPECT_FALSE(why.empty());
      continue;
    }
    ++accepted;
    ASSERT_NO_THROW(fast.process(c));
  }
  EXPECT_GT(accepted, 100);
}
