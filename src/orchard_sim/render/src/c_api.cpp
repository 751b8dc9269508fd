#include "orchard_render/c_api.h"

#include <cstdio>
#include <exception>

#include "orchard_render/camera.h"
#include "orchard_render/depth.h"
#include "orchard_render/dispatch.h"
#include "orchard_render/scene.h"
#include "orchard_render/shading.h"
#include "orchard_render/shadow_map.h"
#include "orchard_render/visibility.h"

using namespace orchard_render;

namespace {

Camera makeCamera(const double* R, const double* t, const double* intr, int w, int h, double near_z, double max_z) {
  Camera cam;
  cam.width = w;
  cam.height = h;
  cam.fx = intr[0];
  cam.fy = intr[1];
  cam.cx = intr[2];
  cam.cy = intr[3];
  for (int i = 0; i < 9; ++i) cam.R[i] = R[i];
  for (int i = 0; i < 3; ++i) cam.t[i] = t[i];
  cam.near_z = near_z;
  cam.max_z = max_z;
  return cam;
}

}  // namespace

extern "C" {

void* orr_scene_create(const float* vertices, int nv, const int32_t* triangles, int nt, const float* attributes,
                       const int32_t* owners, float chunk_size, char* err, int err_len) {
  try {
    return new Scene(vertices, nv, triangles, nt, attributes, owners, chunk_size);
  } catch (const std::exception& e) {
    if (err != nullptr && err_len > 0) std::snprintf(err, err_len, "%s", e.what());
    return nullptr;
  }
}

void orr_scene_destroy(void* scene) { delete static_cast<Scene*>(scene); }

void* orr_shadow_create(void* scene, const float* sun_dir, int size, int ground_owner) {
  return new ShadowMap(*static_cast<Scene*>(scene), sun_dir, size, ground_owner);
}

float orr_shadow_texel(void* shadow) { return static_cast<ShadowMap*>(shadow)->texel(); }

void orr_shadow_destroy(void* shadow) { delete static_cast<ShadowMap*>(shadow); }

int orr_render(void* scene, const double* R, const double* t, const double* intr, int w, int h, double near_z,
               double max_z, float* z, int32_t* draw_tri) {
  return renderVisibility(*static_cast<Scene*>(scene), makeCamera(R, t, intr, w, h, near_z, max_z), z, draw_tri);
}

void orr_ids(void* scene_ptr, const int32_t* draw_tri, int n, int32_t owner_sky, int32_t* tri, int32_t* owner) {
  const Scene& scene = *static_cast<Scene*>(scene_ptr);
  for (int i = 0; i < n; ++i) {
    const int32_t t = draw_tri[i];
    tri[i] = t < 0 ? -1 : scene.tri_id[t];
    owner[i] = t < 0 ? owner_sky : scene.tri_owner[t];
  }
}

void orr_shade(void* scene, const double* R, const double* t, const double* intr, int w, int h, const float* light,
               int noise_levels, const int16_t* lut, void* shadow, float shadow_offset, uint32_t seed, const float* z,
               const int32_t* draw_tri, uint8_t* rgb) {
  Light L;
  for (int k = 0; k < 3; ++k) {
    L.sun_dir[k] = light[k];
    L.sun_rgb[k] = light[3 + k];
    L.ambient_rgb[k] = light[6 + k];
    L.zenith[k] = light[9 + k];
    L.horizon[k] = light[12 + k];
  }
  L.glow_scale = light[15];
  L.haze = light[16];
  L.exposure_scale = light[17];
  L.noise_levels = noise_levels;
  L.srgb_lut = lut;
  shadeFrame(*static_cast<Scene*>(scene), makeCamera(R, t, intr, w, h, 0.0, 1e30), L,
             static_cast<ShadowMap*>(shadow), shadow_offset, seed, z, draw_tri, rgb);
}

void orr_depth_noise(const float* z, int w, int h, const float* p, uint32_t seed, const float* gauss, float* out) {
  const DepthNoise cfg{p[0], p[1], p[2], p[3], p[4], p[5], p[6]};
  applyDepthNoise(z, w, h, cfg, seed, gauss, out);
}

void orr_coloured_cloud(const float* depth, int w, int h, const double* K_depth, const double* R, const double* t,
                        const double* K_colour, int colour_w, int colour_h, const uint8_t* colour, float* cloud,
                        uint8_t* cloud_rgb, float* packed) {
  depthToColouredCloud(depth, w, h, K_depth, R, t, K_colour, colour_w, colour_h, colour, cloud, cloud_rgb, packed);
}

const char* orr_isa(void) { return isaName(); }

}  // extern "C"
