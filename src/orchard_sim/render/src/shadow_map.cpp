#include "orchard_render/shadow_map.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace orchard_render {
namespace {

// Rows u, v, w (row-major 3x3) of an orthonormal frame: w towards the sun, u and v across its rays.
void sunFrame(const float* sun, double* basis) {
  double w[3] = {sun[0], sun[1], sun[2]};
  const double wn = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  for (double& c : w) c /= wn;
  const double helper[3] = {std::fabs(w[2]) > 0.9 ? 1.0 : 0.0, 0.0, std::fabs(w[2]) > 0.9 ? 0.0 : 1.0};
  double u[3] = {helper[1] * w[2] - helper[2] * w[1], helper[2] * w[0] - helper[0] * w[2],
                 helper[0] * w[1] - helper[1] * w[0]};
  const double un = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (double& c : u) c /= un;
  const double v[3] = {w[1] * u[2] - w[2] * u[1], w[2] * u[0] - w[0] * u[2], w[0] * u[1] - w[1] * u[0]};
  for (int k = 0; k < 3; ++k) {
    basis[k] = u[k];
    basis[3 + k] = v[k];
    basis[6 + k] = w[k];
  }
}

// s = (u . p, v . p, w . p)
inline void project(const double* basis, const float* p, double* s) {
  for (int i = 0; i < 3; ++i) s[i] = basis[3 * i] * p[0] + basis[3 * i + 1] * p[1] + basis[3 * i + 2] * p[2];
}

// The (u, v) box of the triangles that cast shadows: all but ground_owner's, unless it owns all.
// Empty (lo = +inf, hi = -inf) for a scene without triangles.
void casterBounds(const Scene& scene, const double* basis, int ground_owner, double* lo, double* hi) {
  const int T = scene.numTriangles();
  bool any_caster = false;
  for (int t = 0; t < T && !any_caster; ++t) any_caster = scene.tri_owner[t] != ground_owner;
  for (int t = 0; t < T; ++t) {
    if (any_caster && scene.tri_owner[t] == ground_owner) continue;
    for (int j = 0; j < 3; ++j) {
      double s[3];
      project(basis, &scene.vertices[3 * scene.triangles[3 * t + j]], s);
      for (int k = 0; k < 2; ++k) {
        lo[k] = std::min(lo[k], s[k]);
        hi[k] = std::max(hi[k], s[k]);
      }
    }
  }
}

// Where the map's texels lie in (u, v): texel (i, j) spans u0 + [i, i + 1) / inv_du, likewise in v.
struct TexelGrid {
  double u0, v0, inv_du, inv_dv;
  int size;
};

// Per texel of `top` (size x size), the largest w of every triangle over its centre.
void rasteriseTops(const Scene& scene, const double* basis, const TexelGrid& grid, float* top) {
  const int T = scene.numTriangles(), size = grid.size;
  for (int t = 0; t < T; ++t) {
    double x[3], y[3], wz[3];
    for (int j = 0; j < 3; ++j) {
      double s[3];
      project(basis, &scene.vertices[3 * scene.triangles[3 * t + j]], s);
      x[j] = (s[0] - grid.u0) * grid.inv_du - 0.5;    // texel (i, j) centred at integer (i, j)
      y[j] = (s[1] - grid.v0) * grid.inv_dv - 0.5;
      wz[j] = s[2];
    }
    const double area = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
    if (area == 0.0) continue;
    const int c0 = std::max(0, static_cast<int>(std::ceil(std::min({x[0], x[1], x[2]}))));
    const int c1 = std::min(size - 1, static_cast<int>(std::floor(std::max({x[0], x[1], x[2]}))));
    const int r0 = std::max(0, static_cast<int>(std::ceil(std::min({y[0], y[1], y[2]}))));
    const int r1 = std::min(size - 1, static_cast<int>(std::floor(std::max({y[0], y[1], y[2]}))));
    const double inv_area = 1.0 / area;
    for (int r = r0; r <= r1; ++r) {
      for (int c = c0; c <= c1; ++c) {
        // barycentric weights of the texel centre
        const double b0 = ((x[1] - c) * (y[2] - r) - (x[2] - c) * (y[1] - r)) * inv_area;
        const double b1 = ((x[2] - c) * (y[0] - r) - (x[0] - c) * (y[2] - r)) * inv_area;
        const double b2 = 1.0 - b0 - b1;
        if (b0 < 0 || b1 < 0 || b2 < 0) continue;
        float& texel_top = top[static_cast<size_t>(r) * size + c];
        texel_top = std::max(texel_top, static_cast<float>(b0 * wz[0] + b1 * wz[1] + b2 * wz[2]));
      }
    }
  }
}

}  // namespace

ShadowMap::ShadowMap(const Scene& scene, const float* sun, int size, int ground_owner) : size_(size) {
  sunFrame(sun, basis_);
  double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  casterBounds(scene, basis_, ground_owner, lo, hi);
  top_.assign(static_cast<size_t>(size) * size, -std::numeric_limits<float>::infinity());
  if (!(lo[0] < hi[0]) || !(lo[1] < hi[1])) return;  // nothing casts a shadow
  const double extent = std::max(hi[0] - lo[0], hi[1] - lo[1]);
  const double pad = 1e-3 * std::max(extent, 1.0);
  u0_ = lo[0] - pad;
  v0_ = lo[1] - pad;
  inv_du_ = size / (hi[0] - lo[0] + 2 * pad);
  inv_dv_ = size / (hi[1] - lo[1] + 2 * pad);
  texel_ = static_cast<float>(std::max(1.0 / inv_du_, 1.0 / inv_dv_));
  // Why 1.5 texels: a sunlit surface must not shade itself across one texel (tilted up to
  // ~55 deg to the sun), while a leaf a few cm above a branch still shades it.
  bias_ = 1.5f * texel_;
  for (int i = 0; i < 9; ++i) basis_f_[i] = static_cast<float>(basis_[i]);
  u0_f_ = static_cast<float>(u0_);
  v0_f_ = static_cast<float>(v0_);
  inv_du_f_ = static_cast<float>(inv_du_);
  inv_dv_f_ = static_cast<float>(inv_dv_);
  size_f_ = static_cast<float>(size_);
  rasteriseTops(scene, basis_, TexelGrid{u0_, v0_, inv_du_, inv_dv_, size}, top_.data());
}

}  // namespace orchard_render
