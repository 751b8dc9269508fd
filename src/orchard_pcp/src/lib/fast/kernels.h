// The inner loops of the fast stages, one table per instruction set (isa.h): kernels_portable.cpp
// (plain C++, every CPU) and kernels_avx2.cpp (x86 intrinsics). Every entry gives the same bits
// in both: the portable one spells out the AVX2 arithmetic lane by lane (8 float lanes, the
// multiply-adds fused with std::fma where AVX2 fuses, the same reduction tree of the lanes).
// Buffers marked "+ 8" are written 8 floats at a time by the vector code.
#pragma once

#include <cstddef>

namespace orchard_pcp {
namespace stages {
namespace fast {

// Weighted quadratic-fit sums of MLS: for d = p - mean, w = exp(-|d|^2 / r2), (u, v, f) = d in the
// (u_axis / r, v_axis / r, n) frame, basis (1, v, v^2, u, uv, u^2). A's 21 entries are sums of
// w u^i v^j with i + j <= 4, of which 15 are distinct: those are kept (mono), b is sum w phi f.
struct QuadSums {
  double mono[15] = {0};  // index monomialIndex(i, j)
  double b[6] = {0};
};

// Monomials u^i v^j (i + j <= 4) by i, then j: 1, v, .., v^4, u, uv, .., uv^3, u^2, .., u^4.
constexpr int monomialIndex(int i, int j) { return 5 * i - i * (i - 1) / 2 + j; }

struct Kernels {
  const char* name;
  // out[j] = |c_j - q|^2 for n candidates (SoA), (dx dx + dy dy) + dz dz, not fused.
  void (*squared_distances)(const float* xs, const float* ys, const float* zs, int n, float qx, float qy, float qz,
                            float* out);
  // How many of d[0..n) are <= t.
  int (*count_below)(const float* d, int n, float t);
  // The values of d[0..n) that are <= t, in order, to out (n + 8); returns how many.
  int (*compact_below)(const float* d, int n, float t, float* out);
  // Sum of sqrt(d[j]): 8 float lanes over whole blocks, the lanes added in order in double, then
  // the tail's square roots.
  double (*sum_sqrt)(const float* d, int n);
  // Candidates with fma(dz, dz, fma(dy, dy, dx dx)) <= r2, relative to q, packed in order to the
  // front of ox, oy, oz (n + 8 each); returns how many.
  int (*neighbours_within)(const float* xs, const float* ys, const float* zs, int n, float qx, float qy, float qz,
                           float r2, float* ox, float* oy, float* oz);
  // Sums of x, y, z, xx, xy, xz, yy, yz, zz of k points, added to m[0..9).
  void (*raw_moments)(const float* dx, const float* dy, const float* dz, int k, double* m);
  // QuadSums of k points (relative to the query) in frame (u axis, v axis, normal, mean: 12
  // floats), added to s.
  void (*quad_sums)(const float* dx, const float* dy, const float* dz, int k, const float* frame, float r2,
                    QuadSums& s);
  // How many points have |((a x + b y) + c z) + d| < t (PCL's plane model's strict test).
  std::size_t (*count_plane)(const float* xs, const float* ys, const float* zs, std::size_t n, const float* plane,
                             float t);
};

// The table of the active instruction set (isa.h's activeIsa).
const Kernels& kernels();

const Kernels& portableKernels();
const Kernels& avx2Kernels();  // built with ORCHARD_PCP_SIMD on x86 only (isa.cpp asks first)

}  // namespace fast
}  // namespace stages
}  // namespace orchard_pcp
