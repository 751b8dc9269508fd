// The rasteriser's core: exact depth, nearest hit, depth limit, near clipping, sun shadows.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "orchard_render/camera.h"
#include "orchard_render/dispatch.h"
#include "orchard_render/scene.h"
#include "orchard_render/shading.h"
#include "orchard_render/shadow_map.h"
#include "orchard_render/visibility.h"

using namespace orchard_render;

namespace {

struct Mesh {
  std::vector<float> v;
  std::vector<int32_t> t;
  std::vector<int32_t> owner;
  // A quad at x = const spanning y in [y0, y1], z in [z0, z1].
  void wallX(float x, float y0, float y1, float z0, float z1, int32_t who) {
    const int32_t b = static_cast<int32_t>(v.size() / 3);
    v.insert(v.end(), {x, y0, z0, x, y1, z0, x, y1, z1, x, y0, z1});
    t.insert(t.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
    owner.insert(owner.end(), {who, who});
  }
  // A quad at z = const spanning x in [x0, x1], y in [y0, y1].
  void floorZ(float z, float x0, float x1, float y0, float y1, int32_t who) {
    const int32_t b = static_cast<int32_t>(v.size() / 3);
    v.insert(v.end(), {x0, y0, z, x1, y0, z, x1, y1, z, x0, y1, z});
    t.insert(t.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
    owner.insert(owner.end(), {who, who});
  }
  Scene scene() const {
    std::vector<float> attr(kNumAttr * owner.size(), 0.0f);
    return Scene(v.data(), static_cast<int>(v.size() / 3), t.data(), static_cast<int>(owner.size()), attr.data(),
                 owner.data(), 2.0f);
  }
};

// Camera at (x, y, z) looking along +x (optical z = map x, optical x = -map y, optical y = -map z).
Camera lookingEast(double x, double y, double z, int w = 64, int h = 48) {
  Camera cam;
  cam.width = w;
  cam.height = h;
  cam.fx = cam.fy = 40.0;
  cam.cx = (w - 1) / 2.0;
  cam.cy = (h - 1) / 2.0;
  const double R[9] = {0, 0, 1, -1, 0, 0, 0, -1, 0};
  for (int i = 0; i < 9; ++i) cam.R[i] = R[i];
  cam.t[0] = x;
  cam.t[1] = y;
  cam.t[2] = z;
  return cam;
}

}  // namespace

TEST(Visibility, AWallAtAKnownDistanceGivesThatOpticalDepthAtEveryPixel) {
  Mesh m;
  m.wallX(2.5f, -20, 20, -20, 20, 7);
  const Scene s = m.scene();
  const Camera cam = lookingEast(0.3, 0.5, 0.2);
  std::vector<float> z(64 * 48);
  std::vector<int32_t> tri(64 * 48);
  EXPECT_EQ(renderVisibility(s, cam, z.data(), tri.data()), 2);
  for (size_t i = 0; i < z.size(); ++i) {
    EXPECT_NEAR(z[i], 2.2, 1e-6) << i;
    EXPECT_GE(tri[i], 0);
  }
}

TEST(Visibility, TheNearestOfTwoWallsIsSeenAndNothingBehindTheCamera) {
  Mesh m;
  m.wallX(5.0f, -20, 20, -20, 20, 1);
  m.wallX(2.0f, -20, 0, -20, 20, 2);   // covers map y < 0: the right half of the image
  m.wallX(-3.0f, -20, 20, -20, 20, 3);  // behind the camera
  const Scene s = m.scene();
  const Camera cam = lookingEast(0, 0, 0);
  std::vector<float> z(64 * 48);
  std::vector<int32_t> tri(64 * 48);
  renderVisibility(s, cam, z.data(), tri.data());
  for (int r = 0; r < 48; ++r) {
    EXPECT_NEAR(z[r * 64 + 5], 5.0, 1e-6);       // left: the far wall
    EXPECT_NEAR(z[r * 64 + 60], 2.0, 1e-6);      // right: the near wall
    EXPECT_EQ(s.tri_owner[tri[r * 64 + 60]], 2);
  }
}

TEST(Visibility, NothingBeyondTheDepthLimitAndNothingWhereNoTriangleIs) {
  Mesh m;
  m.wallX(3.2f, -20, 20, -20, 20, 1);
  m.wallX(2.0f, -0.5f, 0.5f, -0.3f, 0.3f, 2);
  const Scene s = m.scene();
  Camera cam = lookingEast(0, 0, 0);
  cam.max_z = 3.0;
  std::vector<float> z(64 * 48);
  std::vector<int32_t> tri(64 * 48);
  renderVisibility(s, cam, z.data(), tri.data());
  int patch = 0;
  for (size_t i = 0; i < z.size(); ++i) {
    if (tri[i] >= 0) {
      ++patch;
      EXPECT_NEAR(z[i], 2.0, 1e-6);
    } else {
      EXPECT_TRUE(std::isinf(z[i]));
    }
  }
  // The patch spans 0.5 / 2 * fx = 10 px either side of the centre and 6 px up and down.
  EXPECT_NEAR(patch, 20 * 12, 30);
}

TEST(Visibility, ATriangleThroughTheNearPlaneShowsItsFarPart) {
  Mesh m;
  m.floorZ(-1.0f, -5, 10, -10, 10, 1);   // ground 1 m below, starting behind the camera
  const Scene s = m.scene();
  const Camera cam = lookingEast(0, 0, 0);
  std::vector<float> z(64 * 48);
  std::vector<int32_t> tri(64 * 48);
  renderVisibility(s, cam, z.data(), tri.data());
  // Bottom row, centre: the ray (0, (47 - 23.5) / 40, 1) meets z = -1 at depth 40 / 23.5.
  EXPECT_NEAR(z[47 * 64 + 32], 40.0 / 23.5, 1e-5);
  EXPECT_TRUE(std::isinf(z[0]));                 // top row looks above the horizon
}

TEST(ShadowMap, ARoofShadesTheGroundUnderItAndNotBeside) {
  Mesh m;
  m.floorZ(0.0f, -20, 20, -20, 20, -1);          // ground (casts nothing)
  m.floorZ(3.0f, 0, 4, -2, 2, 5);                // roof
  const Scene s = m.scene();
  const float sun[3] = {0, 0, 1};                // noon
  const ShadowMap shadow(s, sun, 512, -1);
  const float under[3] = {2, 0, 0.01f}, beside[3] = {-2, 0, 0.01f}, on_roof[3] = {2, 0, 3.01f};
  EXPECT_EQ(shadow.visible(under), 0.0f);
  EXPECT_EQ(shadow.visible(beside), 1.0f);
  EXPECT_EQ(shadow.visible(on_roof), 1.0f);
}

TEST(Shading, FastSinIsWithinTwoTenThousandthsOfSin) {
  double worst = 0;
  for (int i = -200000; i <= 200000; ++i) {
    const float x = i * 5e-4f;
    worst = std::max(worst, std::fabs(static_cast<double>(fastSin(x)) - std::sin(static_cast<double>(x))));
  }
  EXPECT_LT(worst, 2e-4);
}

TEST(Scene, RefusesATriangleThatPointsPastTheVertices) {
  const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const int32_t t[3] = {0, 1, 3};
  const float attr[kNumAttr] = {};
  const int32_t owner[1] = {0};
  EXPECT_THROW(Scene(v, 3, t, 1, attr, owner, 2.0f), std::invalid_argument);
}

#if defined(__x86_64__)
TEST(Dispatch, EveryInstructionSetGivesTheSameBits) {
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "this CPU has no AVX2: only the baseline build runs";
  Mesh m;
  m.floorZ(0.0f, -20, 20, -20, 20, -1);
  m.floorZ(1.3f, 1, 3, -1.5f, 1.5f, 4);
  m.wallX(6.0f, -20, 20, -1, 5, 2);
  std::vector<float> attr(kNumAttr * m.owner.size());
  for (size_t t = 0; t < m.owner.size(); ++t) {
    float* a = &attr[kNumAttr * t];
    a[kNormal + 2] = 1.0f;
    for (int k = 0; k < 3; ++k) a[kAlbedo + k] = 0.2f + 0.1f * k + 0.01f * t;
    a[kInvCell] = 60.0f;
    a[kCellAmp] = 0.3f;
    a[kPatchFreq] = 3.0f;
    a[kPatchAmp] = 0.2f;
    a[kTint] = 0.3f;
    a[kStripeFreq] = 90.0f;
    a[kStripeAmp] = t % 2 ? 0.2f : 0.0f;
  }
  const Scene s(m.v.data(), static_cast<int>(m.v.size() / 3), m.t.data(), static_cast<int>(m.owner.size()),
                attr.data(), m.owner.data(), 2.0f);
  Camera cam = lookingEast(0, 0, 1.0, 160, 120);
  const double pitch = 0.3;   // look down a little: ground, patch, wall and sky in one image
  const double R[9] = {0, -std::sin(pitch), std::cos(pitch), -1, 0, 0, 0, -std::cos(pitch), -std::sin(pitch)};
  for (int i = 0; i < 9; ++i) cam.R[i] = R[i];
  const float sun[3] = {0.3f, 0.4f, 0.866f};
  const ShadowMap shadow(s, sun, 256, -1);
  Light L{};
  for (int k = 0; k < 3; ++k) {
    L.sun_dir[k] = sun[k];
    L.sun_rgb[k] = 1.0f;
    L.ambient_rgb[k] = 0.2f;
    L.zenith[k] = 0.3f;
    L.horizon[k] = 0.7f;
  }
  L.glow_scale = 1.0f;
  L.haze = 0.004f;
  L.exposure_scale = 4095 * 0.7f;
  L.noise_levels = 3;
  std::vector<int16_t> lut(4096);
  for (int i = 0; i < 4096; ++i) lut[i] = static_cast<int16_t>(i / 16);
  L.srgb_lut = lut.data();
  const size_t n = 160 * 120;
  std::vector<float> z1(n), z2(n);
  std::vector<int32_t> t1(n), t2(n);
  std::vector<uint8_t> c1(3 * n), c2(3 * n);
  baseline::renderVisibility(s, cam, z1.data(), t1.data());
  avx2::renderVisibility(s, cam, z2.data(), t2.data());
  baseline::shadeFrame(s, cam, L, &shadow, 0.01f, 7u, z1.data(), t1.data(), c1.data());
  avx2::shadeFrame(s, cam, L, &shadow, 0.01f, 7u, z1.data(), t1.data(), c2.data());
  EXPECT_EQ(std::memcmp(z1.data(), z2.data(), n * sizeof(float)), 0);
  EXPECT_EQ(t1, t2);
  EXPECT_EQ(c1, c2);
  int kinds[3] = {0, 0, 0};
  for (size_t i = 0; i < n; ++i) kinds[t1[i] < 0 ? 0 : (s.tri_owner[t1[i]] == -1 ? 1 : 2)] += 1;
  EXPECT_GT(kinds[0], 100);   // sky
  EXPECT_GT(kinds[1], 100);   // ground
  EXPECT_GT(kinds[2], 100);   // patch and wall
}
#endif

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
