#include "orchard_render/dispatch.h"

#include <cstdlib>
#include <cstring>

#include "orchard_render/depth.h"
#include "orchard_render/shading.h"
#include "orchard_render/visibility.h"

namespace orchard_render {
namespace {

bool useAvx2() {
#if defined(__x86_64__)
  static const bool use = [] {
    const char* forced = std::getenv("ORR_ISA");
    if (forced != nullptr && std::strcmp(forced, "baseline") == 0) return false;
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return use;
#else
  return false;
#endif
}

}  // namespace

const char* isaName() { return useAvx2() ? "avx2" : "baseline"; }

int renderVisibility(const Scene& scene, const Camera& cam, float* z, int32_t* tri) {
#if defined(__x86_64__)
  if (useAvx2()) return avx2::renderVisibility(scene, cam, z, tri);
#endif
  return baseline::renderVisibility(scene, cam, z, tri);
}

void shadeFrame(const Scene& scene, const Camera& cam, const Light& light, const ShadowMap* shadows, float shadow_offset,
                uint32_t seed, const float* z, const int32_t* tri, uint8_t* rgb) {
#if defined(__x86_64__)
  if (useAvx2()) return avx2::shadeFrame(scene, cam, light, shadows, shadow_offset, seed, z, tri, rgb);
#endif
  baseline::shadeFrame(scene, cam, light, shadows, shadow_offset, seed, z, tri, rgb);
}

void applyDepthNoise(const float* z, int w, int h, const DepthNoise& cfg, uint32_t seed, const float* gauss,
                     float* out) {
#if defined(__x86_64__)
  if (useAvx2()) return avx2::applyDepthNoise(z, w, h, cfg, seed, gauss, out);
#endif
  baseline::applyDepthNoise(z, w, h, cfg, seed, gauss, out);
}

void depthToColouredCloud(const float* depth, int w, int h, const double* K_depth, const double* R, const double* t,
                          const double* K_colour, int colour_w, int colour_h, const uint8_t* colour, float* cloud,
                          uint8_t* cloud_rgb, float* packed) {
#if defined(__x86_64__)
  if (useAvx2())
    return avx2::depthToColouredCloud(depth, w, h, K_depth, R, t, K_colour, colour_w, colour_h, colour, cloud,
                                      cloud_rgb, packed);
#endif
  baseline::depthToColouredCloud(depth, w, h, K_depth, R, t, K_colour, colour_w, colour_h, colour, cloud, cloud_rgb,
                                 packed);
}

}  // namespace orchard_render
