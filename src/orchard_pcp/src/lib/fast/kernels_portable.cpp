// The portable kernels (kernels.h): plain C++ for every CPU, the AVX2 kernels' arithmetic lane by
// lane so that both give the same bits. Built with -ffp-contract=off: the compiler fuses nothing
// on its own (an ARM compiler would otherwise fuse other multiply-adds than AVX2 does), and
// std::fma stands where AVX2 fuses.
#include <cmath>
#include <cstdint>
#include <cstring>

#include "kernels.h"

namespace orchard_pcp {
namespace stages {
namespace fast {
namespace {

constexpr int kLanes = 8;  // the AVX2 kernels' vector width, which the sums' rounding follows

void squaredDistances(const float* xs, const float* ys, const float* zs, int n, float qx, float qy, float qz,
                      float* out) {
  for (int j = 0; j < n; ++j) {
    const float dx = xs[j] - qx, dy = ys[j] - qy, dz = zs[j] - qz;
    out[j] = dx * dx + dy * dy + dz * dz;
  }
}

int countBelow(const float* d, int n, float t) {
  int c = 0;
  for (int j = 0; j < n; ++j) c += d[j] <= t ? 1 : 0;
  return c;
}

int compactBelow(const float* d, int n, float t, float* out) {
  int c = 0;
  for (int j = 0; j < n; ++j) {
    out[c] = d[j];
    c += d[j] <= t ? 1 : 0;
  }
  return c;
}

double sumSqrt(const float* d, int n) {
  float lanes[kLanes] = {0};
  int j = 0;
  for (; j + kLanes <= n; j += kLanes)
    for (int l = 0; l < kLanes; ++l) lanes[l] += std::sqrt(d[j + l]);
  double s = 0.0;
  for (float v : lanes) s += v;
  for (; j < n; ++j) s += std::sqrt(d[j]);
  return s;
}

int neighboursWithin(const float* xs, const float* ys, const float* zs, int n, float qx, float qy, float qz, float r2,
                     float* ox, float* oy, float* oz) {
  int k = 0;
  for (int j = 0; j < n; ++j) {
    const float dx = xs[j] - qx, dy = ys[j] - qy, dz = zs[j] - qz;
    ox[k] = dx;
    oy[k] = dy;
    oz[k] = dz;
    k += std::fma(dz, dz, std::fma(dy, dy, dx * dx)) <= r2 ? 1 : 0;
  }
  return k;
}

// The AVX2 reduction of one vector's lanes: ((0 + 1) + (2 + 3)) + ((4 + 5) + (6 + 7)).
float laneSum(const float* v) { return ((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7])); }

void rawMoments(const float* dx, const float* dy, const float* dz, int k, double* m) {
  float a[9][kLanes] = {{0}};
  for (int i = 0; i < k; i += kLanes)
    for (int l = 0; l < kLanes; ++l) {
      const bool live = i + l < k;  // lanes past k load 0, as AVX2's masked load
      const float x = live ? dx[i + l] : 0.0f, y = live ? dy[i + l] : 0.0f, z = live ? dz[i + l] : 0.0f;
      a[0][l] += x;
      a[1][l] += y;
      a[2][l] += z;
      a[3][l] = std::fma(x, x, a[3][l]);
      a[4][l] = std::fma(x, y, a[4][l]);
      a[5][l] = std::fma(x, z, a[5][l]);
      a[6][l] = std::fma(y, y, a[6][l]);
      a[7][l] = std::fma(y, z, a[7][l]);
      a[8][l] = std::fma(z, z, a[8][l]);
    }
  for (int t = 0; t < 9; ++t) m[t] += laneSum(a[t]);
}

// exp(x) for x <= 0: 2^n p(r), x = n ln2 + r, |r| <= ln2 / 2; relative error < 2e-7 (the AVX2
// kernel's polynomial, operation for operation).
float expNonPositive(float x) {
  x = x > -87.0f ? x : -87.0f;
  const float t = x * 1.44269504f;
  const float n = (t + 12582912.0f) - 12582912.0f;  // round half to even (|t| < 2^22)
  const float r = std::fma(-n, 0.693147181f, x);
  float p = 1.0f / 720.0f;
  p = std::fma(p, r, 1.0f / 120.0f);
  p = std::fma(p, r, 1.0f / 24.0f);
  p = std::fma(p, r, 1.0f / 6.0f);
  p = std::fma(p, r, 0.5f);
  p = std::fma(p, r, 1.0f);
  p = std::fma(p, r, 1.0f);
  const std::int32_t bits = (static_cast<std::int32_t>(n) + 127) * (1 << 23);
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

// One point's contribution to the 21 lane accumulators (15 monomials, then b).
void addQuadTerms(float x, float y, float z, bool live, const float* fr, float minv, float* acc) {
  const float d2 = std::fma(z, z, std::fma(y, y, x * x));
  const float w = live ? expNonPositive(d2 * minv) : 0.0f;
  const float u = std::fma(z, fr[2], std::fma(y, fr[1], x * fr[0]));
  const float v = std::fma(z, fr[5], std::fma(y, fr[4], x * fr[3]));
  const float f = std::fma(z, fr[8], std::fma(y, fr[7], x * fr[6]));
  const float wv = w * v, wu = w * u, wf = w * f;
  const float v2 = v * v, uv = u * v, u2 = u * u;
  const float wv2 = wv * v, wu2 = wu * u;
  acc[monomialIndex(0, 0) * kLanes] += w;
  acc[monomialIndex(0, 1) * kLanes] += wv;
  acc[monomialIndex(1, 0) * kLanes] += wu;
  acc[monomialIndex(0, 2) * kLanes] += wv2;
  acc[monomialIndex(2, 0) * kLanes] += wu2;
  float* a = acc;
  auto fused = [a](int index, float p, float q) { a[index * kLanes] = std::fma(p, q, a[index * kLanes]); };
  fused(monomialIndex(1, 1), wv, u);
  fused(monomialIndex(0, 3), wv2, v);
  fused(monomialIndex(1, 2), wv2, u);
  fused(monomialIndex(2, 1), wu2, v);
  fused(monomialIndex(3, 0), wu2, u);
  fused(monomialIndex(0, 4), wv2, v2);
  fused(monomialIndex(1, 3), wv2, uv);
  fused(monomialIndex(2, 2), wu2, v2);
  fused(monomialIndex(3, 1), wu2, uv);
  fused(monomialIndex(4, 0), wu2, u2);
  acc[15 * kLanes] += wf;  // b, for phi = 1, v, v^2, u, uv, u^2
  fused(16, wf, v);
  fused(17, wf, v2);
  fused(18, wf, u);
  fused(19, wf, uv);
  fused(20, wf, u2);
}

void quadSums(const float* dx, const float* dy, const float* dz, int k, const float* frame, float r2, QuadSums& s) {
  const float minv = -1.0f / r2;
  float acc[21 * kLanes] = {0};  // accumulator t, lane l at t * kLanes + l
  for (int i = 0; i < k; i += kLanes)
    for (int l = 0; l < kLanes; ++l) {
      const bool live = i + l < k;  // lanes past k: coordinates 0, weight 0
      const float x = (live ? dx[i + l] : 0.0f) - frame[9];
      const float y = (live ? dy[i + l] : 0.0f) - frame[10];
      const float z = (live ? dz[i + l] : 0.0f) - frame[11];
      addQuadTerms(x, y, z, live, frame, minv, acc + l);
    }
  for (int t = 0; t < 15; ++t) s.mono[t] += laneSum(acc + t * kLanes);
  for (int t = 0; t < 6; ++t) s.b[t] += laneSum(acc + (15 + t) * kLanes);
}

std::size_t countPlane(const float* xs, const float* ys, const float* zs, std::size_t n, const float* pl, float t) {
  std::size_t c = 0;
  for (std::size_t i = 0; i < n; ++i) c += std::fabs(pl[0] * xs[i] + pl[1] * ys[i] + pl[2] * zs[i] + pl[3]) < t;
  return c;
}

}  // namespace

const Kernels& portableKernels() {
  static const Kernels table{"baseline",       squaredDistances, countBelow, compactBelow, sumSqrt,
                             neighboursWithin, rawMoments,       quadSums,   countPlane};
  return table;
}

}  // namespace fast
}  // namespace stages
}  // namespace orchard_pcp
