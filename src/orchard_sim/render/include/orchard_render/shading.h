// Colour of the simulated D435i's RGB stream: the C++ twin of orchard_sim/shading.py
// (procedural textures keyed on the map position, sun + sky light, sun shadows, haze, sky,
// 12-bit sRGB table and uniform sensor noise). Change the two together.
#pragma once

#include <cstdint>

#include "orchard_render/camera.h"
#include "orchard_render/scene.h"
#include "orchard_render/shadow_map.h"

namespace orchard_render {

struct Light {
  float sun_dir[3];
  float sun_rgb[3];
  float ambient_rgb[3];
  float zenith[3];          // linear
  float horizon[3];
  float glow_scale;         // 1 / intensity; 0 when overcast (no sun disc)
  float haze;               // 1/m
  float exposure_scale;     // 4095 * exposure
  int noise_levels;         // half-width of the sensor noise (8-bit levels)
  const int16_t* srgb_lut;  // 4096 entries
};

// rgb (H*W*3) of every pixel given its first hit (z, tri from renderVisibility).
void shadeFrame(const Scene& scene, const Camera& cam, const Light& light, const ShadowMap* shadows,
                float shadow_offset, uint32_t seed, const float* z, const int32_t* tri, uint8_t* rgb);

// floor of a float in int32 range, without libm (baseline x86-64 has no rounding instruction).
inline float floorFast(float x) {
  const float f = static_cast<float>(static_cast<int32_t>(x));
  return f > x ? f - 1.0f : f;
}

// sin to ~2e-4 (degree-7 odd polynomial after reduction to [-pi/2, pi/2]): the textures'
// waves need no more, and libm's sin costs more than the rest of the shading.
inline float fastSin(float x) {
  x -= 6.28318531f * floorFast(x * 0.159154943f + 0.5f);
  x = x < -3.14159265f ? -3.14159265f : x;
  x = x > 3.14159265f ? 3.14159265f : x;
  // Selects, not branches: the loops that call it become SIMD.
  const float above = 3.14159265f - x, below = -3.14159265f - x;
  x = x > 1.57079633f ? above : x;
  x = x < -1.57079633f ? below : x;
  const float x2 = x * x;
  return x * (1.0f + x2 * (-0.166666667f + x2 * (0.00833333310f + x2 * -0.000198408738f)));
}

}  // namespace orchard_render
