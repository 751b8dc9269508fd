// C interface of the rasteriser for orchard_sim/raster.py (ctypes). Arrays are C-contiguous;
// a function that can fail returns 0 / NULL and writes the reason into err (err_len bytes).
#pragma once

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

// vertices (nv, 3) map; triangles (nt, 3); attributes (nt, 16) = shading.Shader.tri_attr.T;
// owners (nt,); chunk_size: m, side of the ground-plane cells the mesh is culled by.
void* orr_scene_create(const float* vertices, int nv, const int32_t* triangles, int nt, const float* attributes,
                       const int32_t* owners, float chunk_size, char* err, int err_len);
void orr_scene_destroy(void* scene);

// The sun's depth map (size x size texels) for sun_dir (unit, towards the sun); returns its texel (m).
void* orr_shadow_create(void* scene, const float* sun_dir, int size, int ground_owner);
float orr_shadow_texel(void* shadow);
void orr_shadow_destroy(void* shadow);

// camera: R_map_optical (9, row-major), t (3), intrinsics (fx, fy, cx, cy), w, h, near and far
// optical depth. Writes z (h*w, inf where no hit) and draw_tri (h*w, -1 where no hit: the
// scene's own triangle order, for orr_shade and orr_ids). Returns the triangles drawn.
int orr_render(void* scene, const double* R, const double* t, const double* intrinsics, int w, int h,
               double near_z, double max_z, float* z, int32_t* draw_tri);

// The caller's triangle index and the owner of each pixel's draw_tri (owner_sky where none).
void orr_ids(void* scene, const int32_t* draw_tri, int n, int32_t owner_sky, int32_t* tri, int32_t* owner);

// light (18 floats): sun_dir 3, sun_rgb 3, ambient_rgb 3, zenith 3, horizon 3 (linear),
// glow_scale, haze, exposure_scale; lut: 4096 sRGB levels; shadow may be NULL.
void orr_shade(void* scene, const double* R, const double* t, const double* intrinsics, int w, int h,
               const float* light, int noise_levels, const int16_t* lut, void* shadow, float shadow_offset,
               uint32_t seed, const float* z, const int32_t* draw_tri, uint8_t* rgb);

// depth_noise.apply_depth_noise without its blob holes: params = rms_coeff, dropout_prob,
// edge_threshold, edge_dropout_prob, reach, depth_min, depth_max; gauss: 65536 quantiles.
void orr_depth_noise(const float* z, int w, int h, const float* params, uint32_t seed, const float* gauss, float* out);

// depth_noise.depth_to_cloud + colorize_cloud: K_depth / K_colour = fx, fy, cx, cy; R (9), t (3)
// map depth-optical points into the colour optical frame; packed (may be NULL): h*w*4 floats,
// the PointCloud2 x y z rgb points.
void orr_coloured_cloud(const float* depth, int w, int h, const double* K_depth, const double* R, const double* t,
                        const double* K_colour, int colour_w, int colour_h, const uint8_t* colour, float* cloud,
                        uint8_t* cloud_rgb, float* packed);

// The instruction set the per-pixel loops run on: "avx2" or "baseline".
const char* orr_isa(void);

#ifdef __cplusplus
}
#endif
