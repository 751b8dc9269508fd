// Run-time choice of the fastest instruction set for the per-pixel loops. shading.cpp and
// visibility.cpp are compiled once per instruction set into a namespace of its name (ORR_ISA):
// on x86-64 `baseline` (SSE2) and `avx2`, elsewhere (the drone's ARM computer) `baseline` alone.
// The code has no fused multiply-adds (-ffp-contract=off) and only IEEE operations, so every
// version gives the same bits (render_test checks it); dispatch.cpp picks one per call.
#pragma once

#include <cstdint>

#include "orchard_render/camera.h"
#include "orchard_render/scene.h"

namespace orchard_render {

struct Light;
class ShadowMap;
struct DepthNoise;

#define ORR_DECLARE_KERNELS                                                                              \
  int renderVisibility(const Scene& scene, const Camera& cam, float* z, int32_t* tri);                  \
  void shadeFrame(const Scene& scene, const Camera& cam, const Light& light, const ShadowMap* shadows,  \
                  float shadow_offset, uint32_t seed, const float* z, const int32_t* tri, uint8_t* rgb);    \
  void applyDepthNoise(const float* z, int w, int h, const DepthNoise& cfg, uint32_t seed, const float* gauss,   \
                       float* out);                                                                           \
  void depthToColouredCloud(const float* depth, int w, int h, const double* K_depth, const double* R,          \
                            const double* t, const double* K_colour, int colour_w, int colour_h,               \
                            const uint8_t* colour, float* cloud, uint8_t* cloud_rgb, float* packed);

namespace baseline {
ORR_DECLARE_KERNELS
}
#if defined(__x86_64__)
namespace avx2 {
ORR_DECLARE_KERNELS
}
#endif

// "avx2" or "baseline": the version the public functions run on this CPU (ORR_ISA=baseline in
// the environment forces the portable one).
const char* isaName();

}  // namespace orchard_render
