// The AVX2 + FMA kernels (kernels.h), x86 only: built when CMake's ORCHARD_PCP_SIMD is on for an
// x86 target, picked at run time (isa.cpp) on a CPU with both. kernels_portable.cpp does the
// same operations lane by lane: keep the two in step.
#if defined(__x86_64__) || defined(__i386__)

#include <immintrin.h>

#include <array>
#include <cmath>

#include "kernels.h"

#pragma GCC target("avx2,fma")

namespace orchard_pcp {
namespace stages {
namespace fast {
namespace {

// Permutations that move the lanes set in an 8-bit mask to the front (left-packing).
const std::array<std::array<int, 8>, 256>& leftPackTable() {
  static const std::array<std::array<int, 8>, 256> table = [] {
    std::array<std::array<int, 8>, 256> tab{};
    for (int mask = 0; mask < 256; ++mask) {
      int k = 0;
      for (int b = 0; b < 8; ++b)
        if (mask & (1 << b)) tab[mask][k++] = b;
      for (; k < 8; ++k) tab[mask][k] = 0;
    }
    return tab;
  }();
  return table;
}

__m256 leftPack(__m256 v, int mask) {
  const __m256i perm = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(leftPackTable()[mask].data()));
  return _mm256_permutevar8x32_ps(v, perm);
}

void squaredDistances(const float* xs, const float* ys, const float* zs, int n, float qx, float qy, float qz,
                      float* out) {
  const __m256 vqx = _mm256_set1_ps(qx), vqy = _mm256_set1_ps(qy), vqz = _mm256_set1_ps(qz);
  int j = 0;
  for (; j + 8 <= n; j += 8) {
    const __m256 dx = _mm256_sub_ps(_mm256_loadu_ps(xs + j), vqx);
    const __m256 dy = _mm256_sub_ps(_mm256_loadu_ps(ys + j), vqy);
    const __m256 dz = _mm256_sub_ps(_mm256_loadu_ps(zs + j), vqz);
    const __m256 xy = _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy));
    _mm256_storeu_ps(out + j, _mm256_add_ps(xy, _mm256_mul_ps(dz, dz)));
  }
  for (; j < n; ++j) {
    const float dx = xs[j] - qx, dy = ys[j] - qy, dz = zs[j] - qz;
    out[j] = dx * dx + dy * dy + dz * dz;
  }
}

int countBelow(const float* d, int n, float t) {
  const __m256 vt = _mm256_set1_ps(t);
  int c = 0, j = 0;
  for (; j + 8 <= n; j += 8)
    c += __builtin_popcount(static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(_mm256_loadu_ps(d + j), vt, _CMP_LE_OQ))));
  for (; j < n; ++j) c += d[j] <= t ? 1 : 0;
  return c;
}

// The values <= t packed 8 at a time through the permutation table.
int compactBelow(const float* d, int n, float t, float* out) {
  const __m256 vt = _mm256_set1_ps(t);
  int c = 0, j = 0;
  for (; j + 8 <= n; j += 8) {
    const __m256 v = _mm256_loadu_ps(d + j);
    const int mask = _mm256_movemask_ps(_mm256_cmp_ps(v, vt, _CMP_LE_OQ));
    _mm256_storeu_ps(out + c, leftPack(v, mask));
    c += __builtin_popcount(static_cast<unsigned>(mask));
  }
  for (; j < n; ++j) {
    out[c] = d[j];
    c += d[j] <= t ? 1 : 0;
  }
  return c;
}

double sumSqrt(const float* d, int n) {
  __m256 acc = _mm256_setzero_ps();
  int j = 0;
  for (; j + 8 <= n; j += 8) acc = _mm256_add_ps(acc, _mm256_sqrt_ps(_mm256_loadu_ps(d + j)));
  alignas(32) float lanes[8];
  _mm256_store_ps(lanes, acc);
  double s = 0.0;
  for (float v : lanes) s += v;
  for (; j < n; ++j) s += std::sqrt(d[j]);
  return s;
}

int neighboursWithin(const float* xs, const float* ys, const float* zs, int n, float qx, float qy, float qz, float r2,
                     float* ox, float* oy, float* oz) {
  const __m256 vqx = _mm256_set1_ps(qx), vqy = _mm256_set1_ps(qy), vqz = _mm256_set1_ps(qz), vr2 = _mm256_set1_ps(r2);
  int k = 0, j = 0;
  for (; j + 8 <= n; j += 8) {
    const __m256 dx = _mm256_sub_ps(_mm256_loadu_ps(xs + j), vqx);
    const __m256 dy = _mm256_sub_ps(_mm256_loadu_ps(ys + j), vqy);
    const __m256 dz = _mm256_sub_ps(_mm256_loadu_ps(zs + j), vqz);
    const __m256 d2 = _mm256_fmadd_ps(dz, dz, _mm256_fmadd_ps(dy, dy, _mm256_mul_ps(dx, dx)));
    const int mask = _mm256_movemask_ps(_mm256_cmp_ps(d2, vr2, _CMP_LE_OQ));
    if (!mask) continue;
    _mm256_storeu_ps(ox + k, leftPack(dx, mask));
    _mm256_storeu_ps(oy + k, leftPack(dy, mask));
    _mm256_storeu_ps(oz + k, leftPack(dz, mask));
    k += __builtin_popcount(static_cast<unsigned>(mask));
  }
  for (; j < n; ++j) {
    const float dx = xs[j] - qx, dy = ys[j] - qy, dz = zs[j] - qz;
    ox[k] = dx;
    oy[k] = dy;
    oz[k] = dz;
    k += std::fma(dz, dz, std::fma(dy, dy, dx * dx)) <= r2 ? 1 : 0;
  }
  return k;
}

// The lane sums of 8 vectors at once (an add tree over the transposed block): out[i] = sum of v[i].
inline __m256 hsum8(const __m256* v) {
  const __m256 t0 = _mm256_hadd_ps(v[0], v[1]), t1 = _mm256_hadd_ps(v[2], v[3]);
  const __m256 t2 = _mm256_hadd_ps(v[4], v[5]), t3 = _mm256_hadd_ps(v[6], v[7]);
  const __m256 u0 = _mm256_hadd_ps(t0, t1), u1 = _mm256_hadd_ps(t2, t3);
  return _mm256_add_ps(_mm256_permute2f128_ps(u0, u1, 0x20), _mm256_permute2f128_ps(u0, u1, 0x31));
}

// Lane sums of n vectors added to out[0..n) (double).
inline void addLaneSums(const __m256* v, int n, double* out) {
  for (int g = 0; g < n; g += 8) {
    __m256 block[8];
    for (int i = 0; i < 8; ++i) block[i] = g + i < n ? v[g + i] : _mm256_setzero_ps();
    alignas(32) float sums[8];
    _mm256_store_ps(sums, hsum8(block));
    for (int i = 0; i < 8 && g + i < n; ++i) out[g + i] += sums[i];
  }
}

void rawMoments(const float* dx, const float* dy, const float* dz, int k, double* m) {
  __m256 a[9];
  for (auto& v : a) v = _mm256_setzero_ps();
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  for (int i = 0; i < k; i += 8) {
    const __m256i live = _mm256_cmpgt_epi32(_mm256_set1_epi32(k - i), lane);
    const __m256 x = _mm256_maskload_ps(dx + i, live), y = _mm256_maskload_ps(dy + i, live),
                 z = _mm256_maskload_ps(dz + i, live);
    a[0] = _mm256_add_ps(a[0], x);
    a[1] = _mm256_add_ps(a[1], y);
    a[2] = _mm256_add_ps(a[2], z);
    a[3] = _mm256_fmadd_ps(x, x, a[3]);
    a[4] = _mm256_fmadd_ps(x, y, a[4]);
    a[5] = _mm256_fmadd_ps(x, z, a[5]);
    a[6] = _mm256_fmadd_ps(y, y, a[6]);
    a[7] = _mm256_fmadd_ps(y, z, a[7]);
    a[8] = _mm256_fmadd_ps(z, z, a[8]);
  }
  addLaneSums(a, 9, m);
}

// exp(x) for x <= 0 (8 lanes): 2^n * p(r), x = n ln2 + r, |r| <= ln2 / 2; relative error < 2e-7.
inline __m256 exp256(__m256 x) {
  x = _mm256_max_ps(x, _mm256_set1_ps(-87.0f));
  const __m256 n = _mm256_round_ps(_mm256_mul_ps(x, _mm256_set1_ps(1.44269504f)), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  const __m256 r = _mm256_fnmadd_ps(n, _mm256_set1_ps(0.693147181f), x);
  __m256 p = _mm256_set1_ps(1.0f / 720.0f);
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 120.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 24.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 6.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(0.5f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f));
  const __m256i e = _mm256_slli_epi32(_mm256_add_epi32(_mm256_cvtps_epi32(n), _mm256_set1_epi32(127)), 23);
  return _mm256_mul_ps(p, _mm256_castsi256_ps(e));
}

// One block's contribution to the 21 accumulators. Each monomial sum is one add or multiply-add
// of a product already at hand (wv = w v, wu = w u, the degree-2 products): 30 operations per
// block where A's 21 entries took 36.
inline void addQuadTerms(__m256 x, __m256 y, __m256 z, __m256 live, const __m256* fr, __m256 minv, __m256* acc) {
  const __m256 d2 = _mm256_fmadd_ps(z, z, _mm256_fmadd_ps(y, y, _mm256_mul_ps(x, x)));
  const __m256 w = _mm256_and_ps(exp256(_mm256_mul_ps(d2, minv)), live);
  const __m256 u = _mm256_fmadd_ps(z, fr[2], _mm256_fmadd_ps(y, fr[1], _mm256_mul_ps(x, fr[0])));
  const __m256 v = _mm256_fmadd_ps(z, fr[5], _mm256_fmadd_ps(y, fr[4], _mm256_mul_ps(x, fr[3])));
  const __m256 f = _mm256_fmadd_ps(z, fr[8], _mm256_fmadd_ps(y, fr[7], _mm256_mul_ps(x, fr[6])));
  const __m256 wv = _mm256_mul_ps(w, v), wu = _mm256_mul_ps(w, u), wf = _mm256_mul_ps(w, f);
  const __m256 v2 = _mm256_mul_ps(v, v), uv = _mm256_mul_ps(u, v), u2 = _mm256_mul_ps(u, u);
  const __m256 wv2 = _mm256_mul_ps(wv, v), wu2 = _mm256_mul_ps(wu, u);
  acc[monomialIndex(0, 0)] = _mm256_add_ps(acc[monomialIndex(0, 0)], w);
  acc[monomialIndex(0, 1)] = _mm256_add_ps(acc[monomialIndex(0, 1)], wv);
  acc[monomialIndex(1, 0)] = _mm256_add_ps(acc[monomialIndex(1, 0)], wu);
  acc[monomialIndex(0, 2)] = _mm256_add_ps(acc[monomialIndex(0, 2)], wv2);
  acc[monomialIndex(1, 1)] = _mm256_fmadd_ps(wv, u, acc[monomialIndex(1, 1)]);
  acc[monomialIndex(2, 0)] = _mm256_add_ps(acc[monomialIndex(2, 0)], wu2);
  acc[monomialIndex(0, 3)] = _mm256_fmadd_ps(wv2, v, acc[monomialIndex(0, 3)]);
  acc[monomialIndex(1, 2)] = _mm256_fmadd_ps(wv2, u, acc[monomialIndex(1, 2)]);
  acc[monomialIndex(2, 1)] = _mm256_fmadd_ps(wu2, v, acc[monomialIndex(2, 1)]);
  acc[monomialIndex(3, 0)] = _mm256_fmadd_ps(wu2, u, acc[monomialIndex(3, 0)]);
  acc[monomialIndex(0, 4)] = _mm256_fmadd_ps(wv2, v2, acc[monomialIndex(0, 4)]);
  acc[monomialIndex(1, 3)] = _mm256_fmadd_ps(wv2, uv, acc[monomialIndex(1, 3)]);
  acc[monomialIndex(2, 2)] = _mm256_fmadd_ps(wu2, v2, acc[monomialIndex(2, 2)]);
  acc[monomialIndex(3, 1)] = _mm256_fmadd_ps(wu2, uv, acc[monomialIndex(3, 1)]);
  acc[monomialIndex(4, 0)] = _mm256_fmadd_ps(wu2, u2, acc[monomialIndex(4, 0)]);
  acc[15] = _mm256_add_ps(acc[15], wf);  // b, for phi = 1, v, v^2, u, uv, u^2
  acc[16] = _mm256_fmadd_ps(wf, v, acc[16]);
  acc[17] = _mm256_fmadd_ps(wf, v2, acc[17]);
  acc[18] = _mm256_fmadd_ps(wf, u, acc[18]);
  acc[19] = _mm256_fmadd_ps(wf, uv, acc[19]);
  acc[20] = _mm256_fmadd_ps(wf, u2, acc[20]);
}

void quadSums(const float* dx, const float* dy, const float* dz, int k, const float* frame, float r2, QuadSums& s) {
  __m256 fr[12];
  for (int i = 0; i < 12; ++i) fr[i] = _mm256_set1_ps(frame[i]);
  const __m256 minv = _mm256_set1_ps(-1.0f / r2);
  __m256 acc[21];
  for (auto& a : acc) a = _mm256_setzero_ps();
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  for (int i = 0; i < k; i += 8) {
    // The last block is masked: lanes past k load 0 and get weight 0.
    const __m256i live = _mm256_cmpgt_epi32(_mm256_set1_epi32(k - i), lane);
    const __m256 x = _mm256_sub_ps(_mm256_maskload_ps(dx + i, live), fr[9]);
    const __m256 y = _mm256_sub_ps(_mm256_maskload_ps(dy + i, live), fr[10]);
    const __m256 z = _mm256_sub_ps(_mm256_maskload_ps(dz + i, live), fr[11]);
    addQuadTerms(x, y, z, _mm256_castsi256_ps(live), fr, minv, acc);
  }
  double sums[21] = {0};
  addLaneSums(acc, 21, sums);
  for (int t = 0; t < 15; ++t) s.mono[t] += sums[t];
  for (int t = 0; t < 6; ++t) s.b[t] += sums[15 + t];
}

std::size_t countPlane(const float* xs, const float* ys, const float* zs, std::size_t n, const float* pl, float t) {
  const __m256 a = _mm256_set1_ps(pl[0]), b = _mm256_set1_ps(pl[1]), c = _mm256_set1_ps(pl[2]),
               d = _mm256_set1_ps(pl[3]), vt = _mm256_set1_ps(t);
  const __m256 sign = _mm256_set1_ps(-0.0f);
  std::size_t count = 0, i = 0;
  for (; i + 8 <= n; i += 8) {
    __m256 v = _mm256_add_ps(_mm256_mul_ps(a, _mm256_loadu_ps(xs + i)), _mm256_mul_ps(b, _mm256_loadu_ps(ys + i)));
    v = _mm256_add_ps(_mm256_add_ps(v, _mm256_mul_ps(c, _mm256_loadu_ps(zs + i))), d);
    v = _mm256_andnot_ps(sign, v);
    count += __builtin_popcount(static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(v, vt, _CMP_LT_OQ))));
  }
  for (; i < n; ++i) count += std::fabs(pl[0] * xs[i] + pl[1] * ys[i] + pl[2] * zs[i] + pl[3]) < t;
  return count;
}

}  // namespace

const Kernels& avx2Kernels() {
  static const Kernels table{"avx2",           squaredDistances, countBelow, compactBelow, sumSqrt,
                             neighboursWithin, rawMoments,       quadSums,   countPlane};
  return table;
}

}  // namespace fast
}  // namespace stages
}  // namespace orchard_pcp

#endif  // x86
