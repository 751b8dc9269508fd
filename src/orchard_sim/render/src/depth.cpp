#include "orchard_render/depth.h"

#include <cmath>
#include <limits>
#include <vector>

namespace orchard_render {
namespace {

constexpr uint32_t kStreamEdge = 1, kStreamGauss = 2, kStreamDropout = 3;
constexpr float kFar = 1.0e4f;   // stand-in depth of "no return": a tree against the sky is an edge too

float uniform01(uint32_t h) { return static_cast<float>(static_cast<int32_t>(h >> 8)) * (1.0f / 16777216.0f); }

}  // namespace

void applyDepthNoise(const float* z, int w, int h, const DepthNoise& cfg, uint32_t seed, const float* gauss,
                     float* out) {
  const size_t n = static_cast<size_t>(w) * h;
  // Discontinuities are looked for on the depth within reach, as depth_noise.discontinuities.
  std::vector<float> zc(n);
  for (size_t i = 0; i < n; ++i) {
    const bool valid = std::isfinite(z[i]) && z[i] > 0.0f && z[i] <= cfg.reach;
    out[i] = valid ? z[i] : 0.0f;
    zc[i] = valid ? z[i] : kFar;
  }
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const size_t i = static_cast<size_t>(r) * w + c;
      const float v = zc[i];
      bool edge = false;
      if (c > 0) edge |= std::fabs(v - zc[i - 1]) > cfg.edge_threshold;
      if (c + 1 < w) edge |= std::fabs(v - zc[i + 1]) > cfg.edge_threshold;
      if (r > 0) edge |= std::fabs(v - zc[i - w]) > cfg.edge_threshold;
      if (r + 1 < h) edge |= std::fabs(v - zc[i + w]) > cfg.edge_threshold;
      const uint32_t id = static_cast<uint32_t>(i);
      float d = out[i];
      bool keep = d > 0.0f;
      if (edge && cfg.edge_dropout_prob > 0.0f) keep &= uniform01(pixelHash(id, seed, kStreamEdge)) >= cfg.edge_dropout_prob;
      if (cfg.rms_coeff > 0.0f) d += gauss[pixelHash(id, seed, kStreamGauss) >> 16] * (cfg.rms_coeff * d * d);
      if (cfg.dropout_prob > 0.0f) keep &= uniform01(pixelHash(id, seed, kStreamDropout)) >= cfg.dropout_prob;
      keep &= d >= cfg.depth_min && d <= cfg.depth_max;
      out[i] = keep ? d : 0.0f;
    }
  }
}

void depthToColouredCloud(const float* depth, int w, int h, const double* Kd, const double* R, const double* t,
                          const double* Kc, int cw, int ch, const uint8_t* colour, float* cloud, uint8_t* cloud_rgb) {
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
}

}  // namespace orchard_render
