// The sun's depth map: the scene seen along the sun's rays (orthographic), built once per
// scene and lighting; a point is in shadow when something lies nearer to the sun above it.
#pragma once

#include <vector>

#include "orchard_render/scene.h"

namespace orchard_render {

class ShadowMap {
 public:
  // sun: unit vector towards the sun (map); size: texels per side; triangles owned by
  // ground_owner cast no shadow (the ground is the lowest surface) and do not size the map.
  ShadowMap(const Scene& scene, const float* sun, int size, int ground_owner);
  // 1 where the sun reaches map point p (already offset off its surface), else 0
  float visible(const float* p) const;
  float texel() const { return texel_; }

 private:
  double basis_[9];          // rows u, v, w (w towards the sun)
  double u0_ = 0, v0_ = 0, inv_du_ = 1, inv_dv_ = 1;
  int size_ = 0;
  float texel_ = 0, bias_ = 0;
  std::vector<float> top_;   // per texel: largest w (nearest the sun) of any caster
};

}  // namespace orchard_render
