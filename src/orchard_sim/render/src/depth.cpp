#include "orchard_render/depth.h"

#include "orchard_render/dispatch.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "orchard_render/isa_target.h"   // last: this file is built once per instruction set

namespace orchard_render {
namespace ORR_ISA {
namespace {

constexpr uint32_t kStreamEdge = 1, kStreamGauss = 2, kStreamDropout = 3;
constexpr float kFar = 1.0e4f;   // stand-in depth of "no return": a tree against the sky is an edge too

float uniform01(uint32_t h) { return static_cast<float>(static_cast<int32_t>(h >> 8)) * (1.0f / 16777216.0f); }

}  // namespace

void applyDepthNoise(const float* z, int w, int h, const DepthNoise& cfg, uint32_t seed, const float* gauss,
                     float* out) {
  const size_t n = static_cast<size_t>(w) * h;
  // Plain loops over arrays (the compiler makes them SIMD): true depth within reach, then the
  // discontinuities on it (as depth_noise.discontinuities), then the per-pixel draws.
  std::vector<float> zc(n);
  for (size_t i = 0; i < n; ++i) {
    const bool valid = (z[i] > 0.0f) & (z[i] <= cfg.reach);    // false for NaN and inf (no branch: SIMD)
    out[i] = valid ? z[i] : 0.0f;
    zc[i] = valid ? z[i] : kFar;
  }
  std::vector<uint8_t> edge(n, 0);
  const float thr = cfg.edge_threshold;
  for (int r = 0; r < h; ++r) {
    const float* row = &zc[static_cast<size_t>(r) * w];
    uint8_t* e = &edge[static_cast<size_t>(r) * w];
    for (int c = 1; c < w; ++c) {
      const uint8_t step = std::fabs(row[c] - row[c - 1]) > thr;
      e[c] |= step;
      e[c - 1] |= step;
    }
    if (r == 0) continue;
    const float* up = row - w;
    uint8_t* e_up = e - w;
    for (int c = 0; c < w; ++c) {
      const uint8_t step = std::fabs(row[c] - up[c]) > thr;
      e[c] |= step;
      e_up[c] |= step;
    }
  }
  // Every draw is made even where its probability or sigma is 0 (which then changes nothing):
  // no branch in the loop, so it becomes SIMD.
  std::vector<uint32_t> gauss_index(n);
  for (size_t i = 0; i < n; ++i) gauss_index[i] = pixelHash(static_cast<uint32_t>(i), seed, kStreamGauss) >> 16;
  for (size_t i = 0; i < n; ++i) {
    const uint32_t id = static_cast<uint32_t>(i);
    float d = out[i];
    bool keep = d > 0.0f;
    // Bitwise & and selects, not && and branches.
    keep &= !((edge[i] != 0) & (uniform01(pixelHash(id, seed, kStreamEdge)) < cfg.edge_dropout_prob));
    d += gauss[gauss_index[i]] * (cfg.rms_coeff * d * d);
    keep &= uniform01(pixelHash(id, seed, kStreamDropout)) >= cfg.dropout_prob;
    keep &= (d >= cfg.depth_min) & (d <= cfg.depth_max);
    out[i] = keep ? d : 0.0f;
  }
}

void depthToColouredCloud(const float* depth, int w, int h, const double* Kd, const double* R, const double* t,
                          const double* Kc, int cw, int ch, const uint8_t* colour, float* cloud, uint8_t* cloud_rgb,
                          float* packed) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  float Rf[9], tf[3];
  for (int i = 0; i < 9; ++i) Rf[i] = static_cast<float>(R[i]);
  for (int i = 0; i < 3; ++i) tf[i] = static_cast<float>(t[i]);
  const float fxc = static_cast<float>(Kc[0]), fyc = static_cast<float>(Kc[1]);
  const float cxc = static_cast<float>(Kc[2]), cyc = static_cast<float>(Kc[3]);
  std::vector<float> ray_x(w);
  for (int c = 0; c < w; ++c) ray_x[c] = static_cast<float>((c - Kd[2]) / Kd[0]);
  for (int r = 0; r < h; ++r) {
    const float ry = static_cast<float>((r - Kd[3]) / Kd[1]);
    for (int c = 0; c < w; ++c) {
      const size_t i = static_cast<size_t>(r) * w + c;
      const float d = depth[i];
      float* p = cloud + 3 * i;
      uint8_t* rgb = cloud_rgb + 3 * i;
      rgb[0] = rgb[1] = rgb[2] = 0;
      if (!(d > 0.0f) || !std::isfinite(d)) {
        p[0] = p[1] = p[2] = nan;
        continue;
      }
      p[0] = ray_x[c] * d;
      p[1] = ry * d;
      p[2] = d;
      float q[3];
      for (int k = 0; k < 3; ++k) q[k] = Rf[3 * k] * p[0] + Rf[3 * k + 1] * p[1] + Rf[3 * k + 2] * p[2] + tf[k];
      if (!(q[2] > 0.0f)) continue;
      const float u = std::nearbyint(fxc * q[0] / q[2] + cxc);
      const float v = std::nearbyint(fyc * q[1] / q[2] + cyc);
      if (u < 0.0f || v < 0.0f || u >= static_cast<float>(cw) || v >= static_cast<float>(ch)) continue;
      const uint8_t* src = colour + 3 * (static_cast<size_t>(v) * cw + static_cast<size_t>(u));
      rgb[0] = src[0];
      rgb[1] = src[1];
      rgb[2] = src[2];
    }
  }
  if (packed == nullptr) return;
  // sensor_msgs/PointCloud2 points as PCL packs them: x, y, z float32 and rgb as the bits of
  // 0x00RRGGBB (the simulator's organized xyz + rgb cloud, ready to send).
  for (size_t i = 0; i < static_cast<size_t>(w) * h; ++i) {
    packed[4 * i] = cloud[3 * i];
    packed[4 * i + 1] = cloud[3 * i + 1];
    packed[4 * i + 2] = cloud[3 * i + 2];
    const uint32_t bits = (static_cast<uint32_t>(cloud_rgb[3 * i]) << 16) |
                          (static_cast<uint32_t>(cloud_rgb[3 * i + 1]) << 8) | cloud_rgb[3 * i + 2];
    std::memcpy(&packed[4 * i + 3], &bits, sizeof bits);
  }
}

}  // namespace ORR_ISA
}  // namespace orchard_render
