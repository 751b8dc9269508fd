#include "orchard_render/shading.h"

#include "orchard_render/dispatch.h"


#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include "orchard_render/isa_target.h"   // last: this file is built once per instruction set

namespace orchard_render {
namespace ORR_ISA {
namespace {

uint32_t mixBits(uint32_t h) {
  h ^= h >> 15;
  h *= 0x2C1B3C6Du;
  h ^= h >> 12;
  h *= 0x297A2D39u;
  h ^= h >> 15;
  return h;
}

// exp to ~2e-7 relative (2^k e^r, degree-6 polynomial on |r| <= ln2 / 2), in a form the
// compiler vectorises (libm's expf is a call per pixel).
inline float fastExp(float x) {
  x = x < -87.0f ? -87.0f : (x > 88.0f ? 88.0f : x);
  // Round to nearest by adding and removing 1.5 * 2^23 (exact in IEEE float, |x| < 2^22).
  const float k = (x * 1.44269504f + 12582912.0f) - 12582912.0f;
  const float r = x - k * 0.693145752f - k * 1.42860677e-6f;
  const float poly = 1.0f + r * (1.0f + r * (0.5f + r * (0.166666667f + r * (0.0416666667f +
                     r * (0.00833333333f + r * 0.00138888889f)))));
  const int32_t bits = (static_cast<int32_t>(k) + 127) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return poly * scale;
}

// Structure of arrays for one block of pixels: every loop over it is a plain loop over floats,
// which the compiler turns into SIMD.
constexpr int kBlock = 256;
struct Block {
  float a[kNumAttr][kBlock];
  float th[kBlock], rx[kBlock], ry[kBlock], ray_len[kBlock];
  float d[3][kBlock], p[3][kBlock], n[3][kBlock];
  float ndl[kBlock], lit[kBlock], col[3][kBlock];
  int32_t t[kBlock], col_index[kBlock], row_index[kBlock];
  int32_t level[3][kBlock];
};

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


// Texture, light and haze of the hit pixels of a block (shading.texture and Shader.surface).
void shadeHits(const Light& L, Block& b, int n) {
  for (int i = 0; i < n; ++i) {
    const float x = b.p[0][i], y = b.p[1][i], zz = b.p[2][i];
    const float inv = b.a[kInvCell][i];
    // shading._hash01 of the texture cell
    uint32_t h = static_cast<uint32_t>(static_cast<int32_t>(floorFast(x * inv))) * 0x8DA6B343u;
    h ^= static_cast<uint32_t>(static_cast<int32_t>(floorFast(y * inv))) * 0xD8163841u;
    h ^= static_cast<uint32_t>(static_cast<int32_t>(floorFast(zz * inv))) * 0xCB1AB31Fu;
    h ^= 0x9E3779B9u;
    h = mixBits(h);
    // int32, not uint32, to float: SIMD converts signed integers only.
    const float speckle = static_cast<float>(static_cast<int32_t>(h >> 16)) * (1.0f / 65536.0f) - 0.5f;
    const float hue = static_cast<float>(static_cast<int32_t>(h & 0xFFFFu)) * (1.0f / 65536.0f) - 0.5f;
    float bright = 1.0f + b.a[kCellAmp][i] * speckle;
    const float f = b.a[kPatchFreq][i];
    bright += b.a[kPatchAmp][i] * fastSin(f * (x + 0.37f * y + 0.2f * zz)) * fastSin(f * (0.61f * y - 0.29f * x) + 1.3f);
    // Why horizontal position: on a vertical stem it varies around the trunk: vertical fissures.
    bright += b.a[kStripeAmp][i] * fastSin(b.a[kStripeFreq][i] * (0.8f * x + 0.6f * y) + 1.7f * fastSin(9.0f * zz + 2.0f * x));
    bright = bright > 0.05f ? bright : 0.05f;
    const float ndl = b.ndl[i];
    float direct = (ndl > 0.0f ? ndl : 0.0f) * b.lit[i];
    direct += b.a[kTranslucency][i] * (ndl < 0.0f ? -ndl : 0.0f);
    const float sky_light = 0.65f + 0.35f * b.n[2][i];
    const float fog = 1.0f - fastExp(-L.haze * (b.th[i] * b.ray_len[i]));
    for (int k = 0; k < 3; ++k) {
      float v = (b.a[kTint + k][i] * hue + 1.0f) * bright;
      v *= b.a[kAlbedo + k][i];
      v *= direct * L.sun_rgb[k] + sky_light * L.ambient_rgb[k];
      b.col[k][i] = v + fog * (L.horizon[k] - v);
    }
  }
}

// Map direction, hit point and camera-facing normal of every pixel of a block.
void geometry(const float* Rf, const float* o, const Light& L, Block& b, int n) {
  for (int i = 0; i < n; ++i) {
    const float rx = b.rx[i], ry = b.ry[i];
    b.ray_len[i] = std::sqrt(rx * rx + ry * ry + 1.0f);
    float dot = 0.0f;
    for (int k = 0; k < 3; ++k) {
      b.d[k][i] = Rf[3 * k] * rx + Rf[3 * k + 1] * ry + Rf[3 * k + 2];
      b.p[k][i] = o[k] + b.th[i] * b.d[k][i];
      dot += b.a[kNormal + k][i] * b.d[k][i];
    }
    // The side facing the camera is the one lit by the sky.
    const float flip = dot > 0.0f ? -1.0f : 1.0f;
    float ndl = 0.0f;
    for (int k = 0; k < 3; ++k) {
      b.n[k][i] = b.a[kNormal + k][i] * flip;
      ndl += L.sun_dir[k] * b.n[k][i];
    }
    b.ndl[i] = ndl;
  }
}

// shading.Shader.to_uint8: 12-bit linear, the sRGB table, uniform sensor noise in [-k, k]
// per channel (one hash per pixel, 10 bits of it per channel). Three loops: the table lookup
// is a gather, the rest is SIMD.
void encode(const Light& L, const int32_t* lut, uint32_t seed, Block& b, int n, uint8_t* rgb) {
  const int k_noise = L.noise_levels;
  const float span = static_cast<float>(2 * k_noise + 1) / 1024.0f;
  int32_t (&level)[3][kBlock] = b.level;
  for (int k = 0; k < 3; ++k) {
    for (int i = 0; i < n; ++i) {
      float x = b.col[k][i] * L.exposure_scale + 0.5f;
      x = x < 0.0f ? 0.0f : (x > 4095.0f ? 4095.0f : x);
      level[k][i] = static_cast<int32_t>(x);
    }
  }
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < n; ++i) level[k][i] = lut[level[k][i]];
  for (int i = 0; i < n; ++i) {
    const uint32_t h = mixBits(static_cast<uint32_t>(b.col_index[i]) * 0x8DA6B343u ^
                               static_cast<uint32_t>(b.row_index[i]) * 0xD8163841u ^ seed);
    for (int k = 0; k < 3; ++k) {
      // With k = 0 the term is floor(bits / 1024) = 0: no branch.
      int v = level[k][i] + static_cast<int>(static_cast<float>(static_cast<int32_t>((h >> (10 * k)) & 1023u)) * span) -
              k_noise;
      v = v < 0 ? 0 : (v > 255 ? 255 : v);
      rgb[3 * i + k] = static_cast<uint8_t>(v);
    }
  }
}

}  // namespace

void shadeFrame(const Scene& scene, const Camera& cam, const Light& L, const ShadowMap* shadows,
                float shadow_offset, uint32_t seed, const float* z, const int32_t* tri, uint8_t* rgb) {
  const int W = cam.width, H = cam.height;
  const size_t N = static_cast<size_t>(W) * H;
  float Rf[9], o[3];
  for (int i = 0; i < 9; ++i) Rf[i] = static_cast<float>(cam.R[i]);
  for (int i = 0; i < 3; ++i) o[i] = static_cast<float>(cam.t[i]);
  std::vector<float> ray_x(W), ray_y(H);
  for (int c = 0; c < W; ++c) ray_x[c] = static_cast<float>((c - cam.cx) / cam.fx);
  for (int r = 0; r < H; ++r) ray_y[r] = static_cast<float>((r - cam.cy) / cam.fy);
  std::vector<int32_t> lut(L.srgb_lut, L.srgb_lut + 4096);
  std::unique_ptr<Block> block(new Block);
  Block& b = *block;
  for (size_t start = 0; start < N; start += kBlock) {
    const int n = static_cast<int>(std::min<size_t>(kBlock, N - start));
    int c = static_cast<int>(start % W), r = static_cast<int>(start / W);
    for (int i = 0; i < n; ++i) {
      const int32_t t = tri[start + i];
      b.t[i] = t;
      b.col_index[i] = c;
      b.row_index[i] = r;
      b.rx[i] = ray_x[c];
      b.ry[i] = ray_y[r];
      b.th[i] = t >= 0 ? z[start + i] : 0.0f;
      if (t >= 0) {
        const float* a = &scene.tri_attr[static_cast<size_t>(kNumAttr) * t];
        for (int k = 0; k < kNumAttr; ++k) b.a[k][i] = a[k];
      } else {
        for (int k = 0; k < kNumAttr; ++k) b.a[k][i] = 0.0f;
      }
      if (++c == W) {
        c = 0;
        ++r;
      }
    }
    geometry(Rf, o, L, b, n);
    for (int i = 0; i < n; ++i) {
      b.lit[i] = 1.0f;
      // Surfaces turned away from the sun get no direct light anyway: test only the others.
      if (shadows != nullptr && b.t[i] >= 0 && b.ndl[i] > 0.0f) {
        const float q[3] = {b.p[0][i] + shadow_offset * b.n[0][i], b.p[1][i] + shadow_offset * b.n[1][i],
                            b.p[2][i] + shadow_offset * b.n[2][i]};
        b.lit[i] = shadows->visible(q);
      }
    }
    shadeHits(L, b, n);
    for (int i = 0; i < n; ++i) {
      if (b.t[i] >= 0) continue;
      const float du[3] = {b.d[0][i] / b.ray_len[i], b.d[1][i] / b.ray_len[i], b.d[2][i] / b.ray_len[i]};
      float col[3];
      sky(L, du, col);
      for (int k = 0; k < 3; ++k) b.col[k][i] = col[k];
    }
    encode(L, lut.data(), seed, b, n, rgb + 3 * start);
  }
}

}  // namespace ORR_ISA
}  // namespace orchard_render
