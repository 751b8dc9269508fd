// The sun's depth map: the scene seen along the sun's rays (orthographic), built once per
// scene and lighting; a point is in shadow when something lies nearer to the sun above it.
#pragma once

#include <cstddef>
#include <vector>

#include "orchard_render/scene.h"

namespace orchard_render {

class ShadowMap {
 public:
  // sun: unit vector towards the sun (map); size: texels per side. The map spans what is not
  // owned by ground_owner (the ground, lowest and widest, shades only what lies under it;
  // everything where nothing else is).
  ShadowMap(const Scene& scene, const float* sun, int size, int ground_owner);
  // 1 where the sun reaches map point p (already offset off its surface), else 0
  float visible(const float* p) const {
    const float s0 = basis_f_[0] * p[0] + basis_f_[1] * p[1] + basis_f_[2] * p[2] - u0_f_;
    const float s1 = basis_f_[3] * p[0] + basis_f_[4] * p[1] + basis_f_[5] * p[2] - v0_f_;
    const float x = s0 * inv_du_f_, y = s1 * inv_dv_f_;
    if (!(x >= 0.0f && y >= 0.0f && x < size_f_ && y < size_f_)) return 1.0f;
    const float w = basis_f_[6] * p[0] + basis_f_[7] * p[1] + basis_f_[8] * p[2];
    // x, y >= 0: truncation is floor
    return top_[static_cast<size_t>(static_cast<int>(y)) * size_ + static_cast<int>(x)] > w + bias_ ? 0.0f : 1.0f;
  }
  float texel() const { return texel_; }

 private:
  // float copies for the per-pixel lookup (a texel is ~1 cm; float holds 1e-5 m at 100 m)
  float basis_f_[9], u0_f_ = 0, v0_f_ = 0, inv_du_f_ = 1, inv_dv_f_ = 1, size_f_ = 0;
  double basis_[9];          // rows u, v, w (w towards the sun)
  double u0_ = 0, v0_ = 0, inv_du_ = 1, inv_dv_ = 1;
  int size_ = 0;
  float texel_ = 0, bias_ = 0;
  std::vector<float> top_;   // per texel: largest w (nearest the sun) of any caster
};

}  // namespace orchard_render
