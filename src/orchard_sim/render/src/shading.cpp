#include "orchard_render/shading.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace orchard_render {
namespace {

uint32_t mixBits(uint32_t h) {
  h ^= h >> 15;
  h *= 0x2C1B3C6Du;
  h ^= h >> 12;
  h *= 0x297A2D39u;
  h ^= h >> 15;
  return h;
}

// shading._hash01: two uniform floats in [0, 1) per integer cell.
void hash01(float fx, float fy, float fz, float& hi, float& lo) {
  uint32_t h = static_cast<uint32_t>(static_cast<int32_t>(fx)) * 0x8DA6B343u;
  h ^= static_cast<uint32_t>(static_cast<int32_t>(fy)) * 0xD8163841u;
  h ^= static_cast<uint32_t>(static_cast<int32_t>(fz)) * 0xCB1AB31Fu;
  h ^= 0x9E3779B9u;
  h = mixBits(h);
  const float scale = 1.0f / 65536.0f;
  hi = static_cast<float>(h >> 16) * scale;
  lo = static_cast<float>(h & 0xFFFFu) * scale;
}

void sky(const Light& L, const float* d, float* col) {
  const float up = std::pow(std::clamp(d[2], 0.0f, 1.0f), 0.6f);
  const float dim = d[2] < 0 ? 0.85f : 1.0f;
  for (int k = 0; k < 3; ++k) col[k] = (L.horizon[k] + up * (L.zenith[k] - L.horizon[k])) * dim;
  if (L.glow_scale > 0) {
    const float mu = std::clamp(L.sun_dir[0] * d[0] + L.sun_dir[1] * d[1] + L.sun_dir[2] * d[2], 0.0f, 1.0f);
    const float glow = 0.9f * std::pow(mu, 400.0f) + 0.25f * std::pow(mu, 10.0f);
    for (int k = 0; k < 3; ++k) col[k] += L.sun_rgb[k] * L.glow_scale * glow;
  }
}

}  // namespace

void shadeFrame(const Scene& scene, const Camera& cam, const Light& L, const ShadowMap* shadows,
                float shadow_offset, uint32_t seed, const float* z, const int32_t* tri, uint8_t* rgb) {
  const int W = cam.width, H = cam.height;
  float Rf[9], o[3];
  for (int i = 0; i < 9; ++i) Rf[i] = static_cast<float>(cam.R[i]);
  for (int i = 0; i < 3; ++i) o[i] = static_cast<float>(cam.t[i]);
  const int k_noise = L.noise_levels;
  const float noise_span = static_cast<float>(2 * k_noise + 1) / 1024.0f;
  std::vector<float> ray_x(W);
  for (int c = 0; c < W; ++c) ray_x[c] = static_cast<float>((c - cam.cx) / cam.fx);
  for (int r = 0; r < H; ++r) {
    const float ry = static_cast<float>((r - cam.cy) / cam.fy);
    for (int c = 0; c < W; ++c) {
      const size_t px = static_cast<size_t>(r) * W + c;
      const float rx = ray_x[c];
      // map direction of the pixel's ray (optical z = 1), as renderer._rays_T
      float d[3];
      for (int i = 0; i < 3; ++i) d[i] = Rf[3 * i] * rx + Rf[3 * i + 1] * ry + Rf[3 * i + 2];
      const float ray_len = std::sqrt(rx * rx + ry * ry + 1.0f);
      float col[3];
      const int t = tri[px];
      if (t < 0) {
        const float du[3] = {d[0] / ray_len, d[1] / ray_len, d[2] / ray_len};
        sky(L, du, col);
      } else {
        const float* a = &scene.tri_attr[static_cast<size_t>(kNumAttr) * t];
        const float th = z[px];
        const float p[3] = {o[0] + th * d[0], o[1] + th * d[1], o[2] + th * d[2]};
        float n[3] = {a[kNormal], a[kNormal + 1], a[kNormal + 2]};
        if (n[0] * d[0] + n[1] * d[1] + n[2] * d[2] > 0) {   // the side facing the camera
          for (float& x : n) x = -x;
        }
        const float ndl = L.sun_dir[0] * n[0] + L.sun_dir[1] * n[1] + L.sun_dir[2] * n[2];
        // shading.texture
        const float inv = a[kInvCell];
        float speckle, hue;
        hash01(floorFast(p[0] * inv), floorFast(p[1] * inv), floorFast(p[2] * inv), speckle, hue);
        float bright = 1.0f + a[kCellAmp] * (speckle - 0.5f);
        const float f = a[kPatchFreq];
        if (a[kPatchAmp] != 0.0f)
          bright += a[kPatchAmp] * fastSin(f * (p[0] + 0.37f * p[1] + 0.2f * p[2])) *
                    fastSin(f * (0.61f * p[1] - 0.29f * p[0]) + 1.3f);
        if (a[kStripeAmp] > 0.0f)
          bright += a[kStripeAmp] * fastSin(a[kStripeFreq] * (0.8f * p[0] + 0.6f * p[1]) +
                                            1.7f * fastSin(9.0f * p[2] + 2.0f * p[0]));
        bright = std::max(bright, 0.05f);
        hue -= 0.5f;
        // shading.Shader.surface
        float direct = std::max(ndl, 0.0f);
        if (shadows != nullptr && ndl > 0) {
          const float q[3] = {p[0] + shadow_offset * n[0], p[1] + shadow_offset * n[1], p[2] + shadow_offset * n[2]};
          direct *= shadows->visible(q);
        }
        direct += a[kTranslucency] * std::max(-ndl, 0.0f);
        const float sky_light = 0.65f + 0.35f * n[2];
        const float fog = 1.0f - std::exp(-L.haze * th * ray_len);
        for (int k = 0; k < 3; ++k) {
          float v = (a[kTint + k] * hue + 1.0f) * bright;
          v *= a[kAlbedo + k];
          v *= direct * L.sun_rgb[k] + sky_light * L.ambient_rgb[k];
          col[k] = v + fog * (L.horizon[k] - v);
        }
      }
      // shading.Shader.to_uint8, one hash per pixel for the three channels' noise
      const uint32_t h = mixBits(static_cast<uint32_t>(c) * 0x8DA6B343u ^ static_cast<uint32_t>(r) * 0xD8163841u ^ seed);
      for (int k = 0; k < 3; ++k) {
        const float x = std::clamp(col[k] * L.exposure_scale + 0.5f, 0.0f, 4095.0f);
        int level = L.srgb_lut[static_cast<int>(x)];
        if (k_noise > 0)
          level += static_cast<int>(static_cast<float>((h >> (10 * k)) & 1023u) * noise_span) - k_noise;
        rgb[3 * px + k] = static_cast<uint8_t>(std::clamp(level, 0, 255));
      }
    }
  }
}

}  // namespace orchard_render
