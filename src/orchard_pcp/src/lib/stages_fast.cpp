// Grid implementations of the voxel grid, the outlier statistic, MLS and Euclidean clustering.
// No k-d tree: points are bucketed once into a hashed grid of cells (radix-sorted keys), and
// every query visits cells in rings around its own cell until the answer is exact.
#include <immintrin.h>

#include <pcl/common/eigen.h>
#include <pcl/sample_consensus/sac_model_plane.h>

#include <Eigen/Eigenvalues>
#include <array>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>
#include <random>

#include "orchard_pcp/stages.h"

namespace orchard_pcp {
namespace stages {
namespace {

// LSD radix sort of (key, value) pairs by key, stable; skips passes where every byte is equal.
template <typename Key>
void radixSortPairs(std::vector<Key>& keys, std::vector<int>& values) {
  const std::size_t n = keys.size();
  std::vector<Key> k2(n);
  std::vector<int> v2(n);
  for (unsigned shift = 0; shift < sizeof(Key) * 8; shift += 8) {
    std::size_t count[257] = {0};
    for (std::size_t i = 0; i < n; ++i) ++count[((keys[i] >> shift) & 0xFF) + 1];
    bool one_bucket = false;
    for (int b = 1; b <= 256; ++b)
      if (count[b] == n) one_bucket = true;
    if (one_bucket) continue;
    for (int b = 0; b < 256; ++b) count[b + 1] += count[b];
    for (std::size_t i = 0; i < n; ++i) {
      std::size_t dst = count[(keys[i] >> shift) & 0xFF]++;
      k2[dst] = keys[i];
      v2[dst] = values[i];
    }
    keys.swap(k2);
    values.swap(v2);
  }
}

// Points bucketed in cubic cells of edge `cell`; cell coordinates packed into 21 bits each.
class CellGrid {
 public:
  CellGrid(const Cloud& cloud, double cell) : cloud_(cloud), inv_(1.0f / static_cast<float>(cell)), cell_(cell) {
    const std::size_t n = cloud.size();
    order_.resize(n);
    std::vector<std::uint64_t> keys(n);
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
    for (const auto& p : cloud.points) {
      lo = lo.cwiseMin(p.getVector3fMap());
      hi = hi.cwiseMax(p.getVector3fMap());
    }
    // Cell coordinates must fit 21 bits: coarser cells for a cloud of huge extent.
    const double extent = n ? static_cast<double>((hi - lo).maxCoeff()) : 0.0;
    if (extent / cell_ > 1.0e6) {
      cell_ = extent / 1.0e6;
      inv_ = 1.0f / static_cast<float>(cell_);
    }
    origin_ = Eigen::Vector3i(static_cast<int>(std::floor(lo.x() * inv_)), static_cast<int>(std::floor(lo.y() * inv_)),
                              static_cast<int>(std::floor(lo.z() * inv_)));
    for (std::size_t i = 0; i < n; ++i) {
      keys[i] = pack(coord(cloud[i]));
      order_[i] = static_cast<int>(i);
    }
    radixSortPairs(keys, order_);
    // Unique cells and their ranges in order_.
    for (std::size_t i = 0; i < n;) {
      std::size_t j = i + 1;
      while (j < n && keys[j] == keys[i]) ++j;
      cell_keys_.push_back(keys[i]);
      cell_begin_.push_back(static_cast<int>(i));
      i = j;
    }
    cell_begin_.push_back(static_cast<int>(n));
    // Open-addressing hash: key -> cell index.
    std::size_t cap = 16;
    while (cap < cell_keys_.size() * 2) cap <<= 1;
    mask_ = cap - 1;
    slots_.assign(cap, -1);
    for (std::size_t c = 0; c < cell_keys_.size(); ++c) {
      std::size_t h = hash(cell_keys_[c]) & mask_;
      while (slots_[h] >= 0) h = (h + 1) & mask_;
      slots_[h] = static_cast<int>(c);
    }
  }

  Eigen::Vector3i coord(const Point& p) const {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x * inv_)) - origin_.x(),
                           static_cast<int>(std::floor(p.y * inv_)) - origin_.y(),
                           static_cast<int>(std::floor(p.z * inv_)) - origin_.z());
  }
  static std::uint64_t pack(const Eigen::Vector3i& c) {
    // Offsets keep neighbour coordinates (down to -8) non-negative.
    return (static_cast<std::uint64_t>(c.z() + 8) << 42) | (static_cast<std::uint64_t>(c.y() + 8) << 21) |
           static_cast<std::uint64_t>(c.x() + 8);
  }
  // Cell index of cell coordinates, -1 if empty.
  int find(const Eigen::Vector3i& c) const {
    if (c.x() < -8 || c.y() < -8 || c.z() < -8) return -1;
    const std::uint64_t key = pack(c);
    std::size_t h = hash(key) & mask_;
    while (true) {
      int s = slots_[h];
      if (s < 0) return -1;
      if (cell_keys_[s] == key) return s;
      h = (h + 1) & mask_;
    }
  }
  Eigen::Vector3i cellCoord(int c) const {
    std::uint64_t k = cell_keys_[c];
    return Eigen::Vector3i(static_cast<int>(k & 0x1FFFFF) - 8, static_cast<int>((k >> 21) & 0x1FFFFF) - 8,
                           static_cast<int>((k >> 42) & 0x1FFFFF) - 8);
  }
  std::size_t cells() const { return cell_keys_.size(); }
  int begin(int c) const { return cell_begin_[c]; }
  int end(int c) const { return cell_begin_[c + 1]; }
  int point(int slot) const { return order_[slot]; }
  const std::vector<int>& order() const { return order_; }
  double cell() const { return cell_; }
  // Lower corner of cell coordinates in metres.
  Eigen::Vector3f corner(const Eigen::Vector3i& c) const {
    return ((c + origin_).cast<float>()) * static_cast<float>(cell_);
  }

 private:
  static std::size_t hash(std::uint64_t k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return static_cast<std::size_t>(k);
  }
  const Cloud& cloud_;
  float inv_;
  double cell_;
  Eigen::Vector3i origin_;
  std::vector<int> order_;
  std::vector<std::uint64_t> cell_keys_;
  std::vector<int> cell_begin_;
  std::vector<int> slots_;
  std::size_t mask_ = 0;
};

// Offsets with Chebyshev norm exactly r (rings up to 8 built once, thread-safe; larger ones per
// thread).
std::vector<Eigen::Vector3i> makeRing(int q) {
  std::vector<Eigen::Vector3i> v;
  for (int z = -q; z <= q; ++z)
    for (int y = -q; y <= q; ++y)
      for (int x = -q; x <= q; ++x)
        if (std::max(std::abs(x), std::max(std::abs(y), std::abs(z))) == q) v.emplace_back(x, y, z);
  return v;
}

const std::vector<Eigen::Vector3i>& ring(int r) {
  static const std::vector<std::vector<Eigen::Vector3i>> rings = [] {
    std::vector<std::vector<Eigen::Vector3i>> v;
    for (int q = 0; q <= 8; ++q) v.push_back(makeRing(q));
    return v;
  }();
  if (r <= 8) return rings[r];
  thread_local std::vector<Eigen::Vector3i> big;
  big = makeRing(r);
  return big;
}

}  // namespace

void voxelGrid(const Cloud& in, double leaf, Cloud& out) {
  out.clear();
  out.header = in.header;
  out.height = 1;
  out.is_dense = true;
  if (in.empty()) {
    out.width = 0;
    return;
  }
  // pcl::VoxelGrid's arithmetic: float inverse leaf, floor(p * inv) - floor(min * inv).
  const float inv = 1.0f / static_cast<float>(leaf);
  Eigen::Array4f lo = Eigen::Array4f::Constant(std::numeric_limits<float>::max());
  Eigen::Array4f hi = Eigen::Array4f::Constant(std::numeric_limits<float>::lowest());
  for (const auto& p : in.points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    lo = lo.min(p.getArray4fMap());
    hi = hi.max(p.getArray4fMap());
  }
  const std::int64_t dx = static_cast<std::int64_t>((hi[0] - lo[0]) * inv) + 1;
  const std::int64_t dy = static_cast<std::int64_t>((hi[1] - lo[1]) * inv) + 1;
  const std::int64_t dz = static_cast<std::int64_t>((hi[2] - lo[2]) * inv) + 1;
  if (dx * dy * dz > static_cast<std::int64_t>(std::numeric_limits<std::int32_t>::max())) {
    out = in;  // what PCL does when the indices would overflow
    return;
  }
  const int min0 = static_cast<int>(std::floor(lo[0] * inv));
  const int min1 = static_cast<int>(std::floor(lo[1] * inv));
  const int min2 = static_cast<int>(std::floor(lo[2] * inv));
  const int max0 = static_cast<int>(std::floor(hi[0] * inv));
  const int max1 = static_cast<int>(std::floor(hi[1] * inv));
  const std::uint32_t mul1 = static_cast<std::uint32_t>(max0 - min0 + 1);
  const std::uint32_t mul2 = mul1 * static_cast<std::uint32_t>(max1 - min1 + 1);
  std::vector<std::uint32_t> keys;
  std::vector<int> idx;
  keys.reserve(in.size());
  idx.reserve(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    const auto& p = in[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    const int i0 = static_cast<int>(std::floor(p.x * inv) - static_cast<float>(min0));
    const int i1 = static_cast<int>(std::floor(p.y * inv) - static_cast<float>(min1));
    const int i2 = static_cast<int>(std::floor(p.z * inv) - static_cast<float>(min2));
    keys.push_back(static_cast<std::uint32_t>(i0) + static_cast<std::uint32_t>(i1) * mul1 +
                   static_cast<std::uint32_t>(i2) * mul2);
    idx.push_back(static_cast<int>(i));
  }
  radixSortPairs(keys, idx);
  out.reserve(keys.size() / 2);
  for (std::size_t a = 0; a < keys.size();) {
    std::size_t b = a;
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    while (b < keys.size() && keys[b] == keys[a]) sum += in[idx[b++]].getVector3fMap();
    sum /= static_cast<float>(b - a);
    out.push_back(Point(sum.x(), sum.y(), sum.z()));
    a = b;
  }
  out.width = static_cast<std::uint32_t>(out.size());
}

namespace {

// Squared distances from q to n candidates (SoA), vectorized where the CPU allows.
__attribute__((target_clones("avx2", "default"))) void squaredDistances(const float* xs, const float* ys,
                                                                         const float* zs, int n, float qx, float qy,
                                                                         float qz, float* out) {
  for (int j = 0; j < n; ++j) {
    const float dx = xs[j] - qx, dy = ys[j] - qy, dz = zs[j] - qz;
    out[j] = dx * dx + dy * dy + dz * dz;
  }
}

__attribute__((target_clones("avx512f", "avx2", "default"))) int countBelow(const float* d, int n, float t) {
  int c = 0;
  for (int j = 0; j < n; ++j) c += d[j] <= t ? 1 : 0;
  return c;
}

int compactBelowScalar(const float* d, int n, float t, float* out) {
  int c = 0;
  for (int j = 0; j < n; ++j) {
    out[c] = d[j];
    c += d[j] <= t ? 1 : 0;
  }
  return c;
}

// Permutations that move the lanes set in an 8-bit mask to the front (AVX2 left-packing).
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

// AVX2 left-packing of the values <= t (8 at a time, through a table of permutations).
__attribute__((target("avx2"))) int compactBelowAvx2(const float* d, int n, float t, float* out) {
  const auto& table = leftPackTable();
  const __m256 vt = _mm256_set1_ps(t);
  int c = 0, j = 0;
  for (; j + 8 <= n; j += 8) {
    const __m256 v = _mm256_loadu_ps(d + j);
    const int mask = _mm256_movemask_ps(_mm256_cmp_ps(v, vt, _CMP_LE_OQ));
    const __m256i perm = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(table[mask].data()));
    _mm256_storeu_ps(out + c, _mm256_permutevar8x32_ps(v, perm));
    c += __builtin_popcount(static_cast<unsigned>(mask));
  }
  for (; j < n; ++j) {
    out[c] = d[j];
    c += d[j] <= t ? 1 : 0;
  }
  return c;
}

const bool kHaveAvx2 = __builtin_cpu_supports("avx2");

// out needs n + 8 floats (the vector path stores 8 at a time).
int compactBelow(const float* d, int n, float t, float* out) {
  return kHaveAvx2 ? compactBelowAvx2(d, n, t, out) : compactBelowScalar(d, n, t, out);
}

__attribute__((target("avx2"))) double sumSqrtAvx2(const float* d, int n) {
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

double sumSqrt(const float* d, int n) {
  if (kHaveAvx2) return sumSqrtAvx2(d, n);
  double s = 0.0;
  for (int j = 0; j < n; ++j) s += std::sqrt(static_cast<double>(d[j]));
  return s;
}

const bool kHaveAvx512 = __builtin_cpu_supports("avx512f");

// The largest of d[0..n) (n >= 1), and the first index of a value in d[0..n) (present): exact
// either way, vectorized because the scalar loops are latency-bound chains.
__attribute__((target("avx512f"))) float maxOfAvx512(const float* d, int n) {
  __m512 best = _mm512_set1_ps(-std::numeric_limits<float>::infinity());
  for (int j = 0; j < n; j += 16) {
    const __mmask16 live = n - j >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << (n - j)) - 1u);
    best = _mm512_mask_max_ps(best, live, best, _mm512_maskz_loadu_ps(live, d + j));
  }
  return _mm512_reduce_max_ps(best);
}

__attribute__((target("avx512f"))) int firstIndexOfAvx512(const float* d, int n, float value) {
  const __m512 v = _mm512_set1_ps(value);
  for (int j = 0; j < n; j += 16) {
    const __mmask16 live = n - j >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << (n - j)) - 1u);
    const unsigned hit = _mm512_mask_cmp_ps_mask(live, _mm512_maskz_loadu_ps(live, d + j), v, _CMP_EQ_OQ);
    if (hit) return j + __builtin_ctz(hit);
  }
  return 0;
}

float maxOf(const float* d, int n) {
  if (kHaveAvx512) return maxOfAvx512(d, n);
  float best = d[0];
  for (int j = 1; j < n; ++j) best = std::max(best, d[j]);
  return best;
}

int firstIndexOf(const float* d, int n, float value) {
  if (kHaveAvx512) return firstIndexOfAvx512(d, n, value);
  for (int j = 0; j < n; ++j)
    if (d[j] == value) return j;
  return 0;
}

// The `want` smallest of d[0..n) (n >= want) moved to buf[0..want); returns the largest of them.
// A threshold t is searched first (vectorized counts, starting from `guess`, the previous query's
// answer) so that only a few values above the want-th remain to be dropped one by one.
float selectSmallestIn(const float* d, int n, int want, float& guess, std::vector<float>& buf) {
  buf.resize(static_cast<std::size_t>(n) + 8);
  float t = guess > 0.0f ? guess : 0.0f;
  int c = t > 0.0f ? countBelow(d, n, t) : 0;
  float lo = 0.0f, hi = std::numeric_limits<float>::infinity();  // count(lo) < want <= count(hi)
  const int slack = 3;
  bool found = false;
  for (int iter = 0; iter < 12 && t > 0.0f; ++iter) {
    if (c >= want) {
      hi = t;
      if (c <= want + slack) {
        found = true;
        break;
      }
    } else {
      lo = t;
    }
    // Points lie on surfaces: count ~ t (squared radius); bisect once bracketed.
    float next = t * static_cast<float>(want + 1) / static_cast<float>(std::max(c, 1));
    if (std::isfinite(hi) && (next <= lo || next >= hi)) next = 0.5f * (lo + hi);
    if (!(next > 0.0f) || next == t) break;
    t = next;
    c = countBelow(d, n, t);
  }
  if (!found) {
    if (std::isfinite(hi)) {
      t = hi;
    } else {
      std::copy(d, d + n, buf.begin());
      std::nth_element(buf.begin(), buf.begin() + (want - 1), buf.begin() + n);
      guess = buf[want - 1];
      return buf[want - 1];
    }
  }
  int m = compactBelow(d, n, t, buf.data());
  if (m - want > 8) {
    std::nth_element(buf.begin(), buf.begin() + (want - 1), buf.begin() + m);
    guess = buf[want - 1];
    return buf[want - 1];
  }
  while (m > want) {  // drop the largest (its first occurrence), a few times
    const int arg = firstIndexOf(buf.data(), m, maxOf(buf.data(), m));
    buf[arg] = buf[--m];
  }
  const float kth = maxOf(buf.data(), want);
  guess = kth;
  return kth;
}

// Squared distances from q to n candidates (SoA) that are <= t, packed to out (n + 16 floats);
// returns how many. AVX-512: one pass, compress-stored 16 at a time.
__attribute__((target("avx512f"))) int distancesBelowAvx512(const float* xs, const float* ys, const float* zs, int n,
                                                             float qx, float qy, float qz, float t, float* out) {
  const __m512 vqx = _mm512_set1_ps(qx), vqy = _mm512_set1_ps(qy), vqz = _mm512_set1_ps(qz), vt = _mm512_set1_ps(t);
  int c = 0;
  for (int j = 0; j < n; j += 16) {
    const __mmask16 live = n - j >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << (n - j)) - 1u);
    const __m512 dx = _mm512_sub_ps(_mm512_maskz_loadu_ps(live, xs + j), vqx);
    const __m512 dy = _mm512_sub_ps(_mm512_maskz_loadu_ps(live, ys + j), vqy);
    const __m512 dz = _mm512_sub_ps(_mm512_maskz_loadu_ps(live, zs + j), vqz);
    const __m512 d2 = _mm512_fmadd_ps(dz, dz, _mm512_fmadd_ps(dy, dy, _mm512_mul_ps(dx, dx)));
    const __mmask16 below = _mm512_mask_cmp_ps_mask(live, d2, vt, _CMP_LE_OQ);
    _mm512_storeu_ps(out + c, _mm512_maskz_compress_ps(below, d2));
    c += __builtin_popcount(static_cast<unsigned>(below));
  }
  return c;
}

int distancesBelow(const float* xs, const float* ys, const float* zs, int n, float qx, float qy, float qz, float t,
                   float* out, std::vector<float>& tmp) {
  if (kHaveAvx512) return distancesBelowAvx512(xs, ys, zs, n, qx, qy, qz, t, out);
  tmp.resize(static_cast<std::size_t>(n));
  squaredDistances(xs, ys, zs, n, qx, qy, qz, tmp.data());
  return compactBelow(tmp.data(), n, t, out);
}

// A bitonic sorting network of 16 lanes (ascending): per stage, each lane's partner and the lanes
// that keep the larger of the pair.
struct SortStage {
  std::array<int, 16> partner;
  unsigned keep_max;
};

const std::array<SortStage, 10>& bitonicNetwork16() {
  static const std::array<SortStage, 10> net = [] {
    std::array<SortStage, 10> st{};
    int t = 0;
    for (int k = 2; k <= 16; k <<= 1)
      for (int j = k >> 1; j > 0; j >>= 1, ++t) {
        st[t].keep_max = 0;
        for (int i = 0; i < 16; ++i) {
          st[t].partner[i] = i ^ j;
          if (((i & j) != 0) != ((i & k) != 0)) st[t].keep_max |= 1u << i;
        }
      }
    return st;
  }();
  return net;
}

__attribute__((target("avx512f"))) __m512 sort16Avx512(__m512 v) {
  for (const SortStage& s : bitonicNetwork16()) {
    const __m512 p = _mm512_permutexvar_ps(_mm512_loadu_si512(s.partner.data()), v);
    v = _mm512_mask_blend_ps(static_cast<__mmask16>(s.keep_max), _mm512_min_ps(v, p), _mm512_max_ps(v, p));
  }
  return v;
}

// How many of d[0..n) are <= a and <= b, in one pass.
__attribute__((target("avx512f"))) void countBelow2Avx512(const float* d, int n, float a, float b, int& ca,
                                                           int& cb) {
  const __m512 va = _mm512_set1_ps(a), vb = _mm512_set1_ps(b);
  ca = cb = 0;
  for (int j = 0; j < n; j += 16) {
    const __mmask16 live = n - j >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << (n - j)) - 1u);
    const __m512 v = _mm512_maskz_loadu_ps(live, d + j);
    ca += __builtin_popcount(static_cast<unsigned>(_mm512_mask_cmp_ps_mask(live, v, va, _CMP_LE_OQ)));
    cb += __builtin_popcount(static_cast<unsigned>(_mm512_mask_cmp_ps_mask(live, v, vb, _CMP_LE_OQ)));
  }
}

// The sum of the square roots of the `want` smallest of d[0..n) (n >= want) and the largest of
// them, exact and without moving the values: thresholds lo < hi are searched from `guess` (the
// previous query's answer; counts grow ~ linearly with a squared radius on surfaces) until
// count(<= lo) < want <= count(<= hi) with at most 16 values in (lo, hi]; those are sorted in one
// register. False when no such bracket turns up in a few passes (many ties).
__attribute__((target("avx512f"))) bool smallestSqrtSumAvx512(const float* d, int n, int want, float guess,
                                                               float& kth, double& sum) {
  float lo = -1.0f, hi = std::numeric_limits<float>::infinity();  // count(<= -1) = 0
  int clo = 0, chi = n;
  for (int iter = 0; iter < 6 && chi - clo > 16; ++iter) {
    float a, b;
    if (lo >= 0.0f && std::isfinite(hi)) {  // bracketed: interpolate the count linearly
      const float per = (hi - lo) / static_cast<float>(chi - clo);
      a = lo + per * static_cast<float>(want - 4 - clo);
      b = lo + per * static_cast<float>(want + 4 - clo);
    } else {
      const float rho = std::isfinite(hi) ? static_cast<float>(chi) / hi
                        : clo > 0         ? static_cast<float>(clo) / lo
                                          : static_cast<float>(want) / guess;
      a = static_cast<float>(want - 4) / rho;
      b = static_cast<float>(want + 4) / rho;
    }
    int ca, cb;
    countBelow2Avx512(d, n, a, b, ca, cb);
    for (const auto& [t, c] : {std::pair<float, int>(a, ca), std::pair<float, int>(b, cb)}) {
      if (c < want && t > lo) {
        lo = t;
        clo = c;
      } else if (c >= want && t < hi) {
        hi = t;
        chi = c;
      }
    }
  }
  if (chi - clo > 16) return false;
  const __m512 vlo = _mm512_set1_ps(lo), vhi = _mm512_set1_ps(hi);
  __m512 acc = _mm512_setzero_ps();
  alignas(64) float amb[32];
  int na = 0;
  for (int j = 0; j < n; j += 16) {
    const __mmask16 live = n - j >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << (n - j)) - 1u);
    const __m512 v = _mm512_maskz_loadu_ps(live, d + j);
    const __mmask16 below = _mm512_mask_cmp_ps_mask(live, v, vlo, _CMP_LE_OQ);
    const __mmask16 between = _mm512_mask_cmp_ps_mask(live & ~below, v, vhi, _CMP_LE_OQ);
    acc = _mm512_add_ps(acc, _mm512_maskz_sqrt_ps(below, v));
    _mm512_storeu_ps(amb + na, _mm512_maskz_compress_ps(between, v));
    na += __builtin_popcount(static_cast<unsigned>(between));
  }
  const int r = want - clo;  // 1 <= r <= na
  const __m512 sorted = sort16Avx512(_mm512_mask_loadu_ps(_mm512_set1_ps(std::numeric_limits<float>::infinity()),
                                                          static_cast<__mmask16>((1u << na) - 1u), amb));
  acc = _mm512_add_ps(acc, _mm512_maskz_sqrt_ps(static_cast<__mmask16>((1u << r) - 1u), sorted));
  _mm512_store_ps(amb, sorted);
  kth = amb[r - 1];
  sum = _mm512_reduce_add_ps(acc);
  return true;
}

// The largest of the `want` smallest of d[0..n) (n >= want) and the sum of the square roots of
// those `want` (buf: scratch).
float smallestSqrtSum(const float* d, int n, int want, float& guess, std::vector<float>& buf, double& sum) {
  float kth;
  if (kHaveAvx512 && guess > 0.0f && smallestSqrtSumAvx512(d, n, want, guess, kth, sum)) {
    guess = kth;
    return kth;
  }
  kth = selectSmallestIn(d, n, want, guess, buf);
  sum = sumSqrt(buf.data(), want);
  return kth;
}

// selectSmallestIn on a prefilter: the values below a generous threshold (1.6 x the previous
// query's answer, squared: ~1.26 x in distance) are packed first, so that the threshold search
// runs on ~1.5 x `want` values instead of all candidates. When at least `want` values pass, the
// `want` smallest are all among them: the same answer.
float selectSmallest(const float* d, int n, int want, float& guess, std::vector<float>& buf,
                     std::vector<float>& pre) {
  if (guess > 0.0f && n > 3 * want) {
    float t = guess * 1.6f;
    pre.resize(static_cast<std::size_t>(n) + 8);
    for (int tries = 0; tries < 3; ++tries, t *= 2.0f) {
      const int m = compactBelow(d, n, t, pre.data());
      if (m >= want) return selectSmallestIn(pre.data(), m, want, guess, buf);
    }
  }
  return selectSmallestIn(d, n, want, guess, buf);
}

}  // namespace

void meanKnnDistances(const Cloud& in, int k, std::vector<float>& mean_distance, double spacing) {
  const std::size_t n = in.size();
  mean_distance.assign(n, 0.0f);
  if (n == 0) return;
  const int want = std::min<int>(k + 1, static_cast<int>(n));  // the query point itself included
  std::vector<float> d2, buf, pre;
  float guess = 0.0f;
  // All points of the cloud as candidates of query i (small clouds, and the rare query whose
  // rings of cells grow too far).
  auto brute = [&](std::size_t i) {
    d2.resize(n);
    const Eigen::Vector3f q = in[i].getVector3fMap();
    for (std::size_t j = 0; j < n; ++j) d2[j] = (in[j].getVector3fMap() - q).squaredNorm();
    selectSmallest(d2.data(), static_cast<int>(n), want, guess, buf, pre);
    mean_distance[i] = static_cast<float>(sumSqrt(buf.data(), want) / k);
  };
  if (n <= 1024) {
    for (std::size_t i = 0; i < n; ++i) brute(i);
    return;
  }
  // Cell edge: about the radius holding `want` points, so that the 27 cells around a point hold
  // its neighbours. Start from the bounding box density, refine on the occupied cells.
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  for (const auto& p : in.points) {
    lo = lo.cwiseMin(p.getVector3fMap());
    hi = hi.cwiseMax(p.getVector3fMap());
  }
  const double volume = std::max(1e-9, static_cast<double>((hi - lo).cwiseMax(0.01f).prod()));
  double cell = std::max(1e-3, std::cbrt(volume / static_cast<double>(n) * want));
  // Points lie on surfaces: with a known spacing (the voxel leaf), about want / 2.5 per cell.
  if (spacing > 0.0) cell = std::max(1e-3, spacing * std::sqrt(want / 2.5));
  std::unique_ptr<CellGrid> grid;
  for (int iter = 0; iter < 3; ++iter) {
    grid.reset(new CellGrid(in, cell));
    const double per_cell = static_cast<double>(n) / static_cast<double>(grid->cells());
    const double target = want / 2.5;
    if (per_cell > 0.6 * target && per_cell < 1.8 * target) break;
    cell *= std::sqrt(target / per_cell);  // points lie on surfaces: count ~ cell^2
    cell = std::max(cell, 1e-3);
  }
  const CellGrid& g = *grid;
  // Points in cell order, SoA.
  std::vector<float> xs(n), ys(n), zs(n);
  for (std::size_t s = 0; s < n; ++s) {
    const auto& p = in[g.point(static_cast<int>(s))];
    xs[s] = p.x;
    ys[s] = p.y;
    zs[s] = p.z;
  }
  const float sz = static_cast<float>(g.cell());
  std::vector<float> cx, cy, cz;
  cx.reserve(4096);
  cy.reserve(4096);
  cz.reserve(4096);
  constexpr int kMaxRings = 12;
  for (std::size_t ci = 0; ci < g.cells(); ++ci) {
    const Eigen::Vector3i home = g.cellCoord(static_cast<int>(ci));
    const Eigen::Vector3f c0 = g.corner(home);
    int rings = 1;
    auto gather = [&](int r_from, int r_to) {
      for (int r = r_from; r <= r_to; ++r)
        for (const auto& off : ring(r)) {
          const int c = g.find(home + off);
          if (c < 0) continue;
          cx.insert(cx.end(), xs.begin() + g.begin(c), xs.begin() + g.end(c));
          cy.insert(cy.end(), ys.begin() + g.begin(c), ys.begin() + g.end(c));
          cz.insert(cz.end(), zs.begin() + g.begin(c), zs.begin() + g.end(c));
        }
    };
    cx.clear();
    cy.clear();
    cz.clear();
    gather(0, 1);
    for (int slot = g.begin(static_cast<int>(ci)); slot < g.end(static_cast<int>(ci)); ++slot) {
      const float qx = xs[slot], qy = ys[slot], qz = zs[slot];
      const Eigen::Vector3f a(qx - c0.x(), qy - c0.y(), qz - c0.z());
      const float face = std::min(a.minCoeff(), sz - a.maxCoeff());
      float kth = 0.0f;
      double sum = 0.0;
      bool exact = true;
      while (true) {
        const int m = static_cast<int>(cx.size());
        const bool all = m >= static_cast<int>(n);
        // First the candidates within 1.26 x the previous query's k-th distance (one fused pass):
        // when `want` of them pass, the `want` nearest are among them.
        if (guess > 0.0f && m > 3 * want) {
          pre.resize(static_cast<std::size_t>(m) + 16);
          const int c = distancesBelow(cx.data(), cy.data(), cz.data(), m, qx, qy, qz, guess * 1.6f, pre.data(), d2);
          if (c >= want) {
            kth = smallestSqrtSum(pre.data(), c, want, guess, buf, sum);
            const float bound = face + static_cast<float>(rings) * sz;
            if (kth <= bound * bound || all) break;
            if (rings >= kMaxRings) {
              exact = false;
              break;
            }
            gather(rings + 1, rings + 1);
            ++rings;
            continue;
          }
        }
        d2.resize(static_cast<std::size_t>(m));
        squaredDistances(cx.data(), cy.data(), cz.data(), m, qx, qy, qz, d2.data());
        if (m >= want) {
          kth = selectSmallest(d2.data(), m, want, guess, buf, pre);
          sum = sumSqrt(buf.data(), want);
          const float bound = face + static_cast<float>(rings) * sz;
          if (kth <= bound * bound || all) break;
        } else if (all) {
          break;
        }
        if (rings >= kMaxRings) {
          exact = false;
          break;
        }
        // Not provably exact yet: one more ring of cells for this cell's remaining points.
        gather(rings + 1, rings + 1);
        ++rings;
      }
      if (!exact) {
        brute(static_cast<std::size_t>(g.point(slot)));
        continue;
      }
      // The query's own 0 is among the `want` values: the mean is over its k neighbours.
      mean_distance[g.point(slot)] = static_cast<float>(sum / k);
    }
  }
}

void outliersGrid(const Cloud& in, int k, double stddev_mul, Cloud& out, double spacing) {
  out.clear();
  out.header = in.header;
  if (in.size() <= static_cast<std::size_t>(k)) {
    out = in;
    return;
  }
  std::vector<float> dist;
  meanKnnDistances(in, k, dist, spacing);
  // pcl::StatisticalOutlierRemoval's statistic: mean and sample std of the mean distances.
  double sum = 0.0, sq = 0.0;
  for (float d : dist) {
    sum += d;
    sq += static_cast<double>(d) * d;
  }
  const double n = static_cast<double>(dist.size());
  const double mean = sum / n;
  const double stddev = std::sqrt((sq - sum * sum / n) / (n - 1.0));
  const double threshold = mean + stddev_mul * stddev;
  out.reserve(in.size());
  for (std::size_t i = 0; i < in.size(); ++i)
    if (!(dist[i] > threshold)) out.push_back(in[i]);
  out.width = static_cast<std::uint32_t>(out.size());
  out.height = 1;
  out.is_dense = true;
}

namespace {

// Candidates within r of q, relative to q, packed to the front of ox, oy, oz (which need n + 8
// floats); returns how many.
int neighboursWithinScalar(const float* xs, const float* ys, const float* zs, int n, float qx, float qy, float qz,
                           float r2, float* ox, float* oy, float* oz) {
  int k = 0;
  for (int j = 0; j < n; ++j) {
    const float dx = xs[j] - qx, dy = ys[j] - qy, dz = zs[j] - qz;
    ox[k] = dx;
    oy[k] = dy;
    oz[k] = dz;
    k += dx * dx + dy * dy + dz * dz <= r2 ? 1 : 0;
  }
  return k;
}

__attribute__((target("avx2,fma"))) int neighboursWithinAvx2(const float* xs, const float* ys, const float* zs, int n,
                                                              float qx, float qy, float qz, float r2, float* ox,
                                                              float* oy, float* oz) {
  const auto& table = leftPackTable();
  const __m256 vqx = _mm256_set1_ps(qx), vqy = _mm256_set1_ps(qy), vqz = _mm256_set1_ps(qz), vr2 = _mm256_set1_ps(r2);
  int k = 0, j = 0;
  for (; j + 8 <= n; j += 8) {
    const __m256 dx = _mm256_sub_ps(_mm256_loadu_ps(xs + j), vqx);
    const __m256 dy = _mm256_sub_ps(_mm256_loadu_ps(ys + j), vqy);
    const __m256 dz = _mm256_sub_ps(_mm256_loadu_ps(zs + j), vqz);
    const __m256 d2 = _mm256_fmadd_ps(dz, dz, _mm256_fmadd_ps(dy, dy, _mm256_mul_ps(dx, dx)));
    const int mask = _mm256_movemask_ps(_mm256_cmp_ps(d2, vr2, _CMP_LE_OQ));
    if (!mask) continue;
    const __m256i perm = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(table[mask].data()));
    _mm256_storeu_ps(ox + k, _mm256_permutevar8x32_ps(dx, perm));
    _mm256_storeu_ps(oy + k, _mm256_permutevar8x32_ps(dy, perm));
    _mm256_storeu_ps(oz + k, _mm256_permutevar8x32_ps(dz, perm));
    k += __builtin_popcount(static_cast<unsigned>(mask));
  }
  return k + neighboursWithinScalar(xs + j, ys + j, zs + j, n - j, qx, qy, qz, r2, ox + k, oy + k, oz + k);
}

// The same, 16 at a time (ox, oy, oz need n + 16 floats).
__attribute__((target("avx512f"))) int neighboursWithinAvx512(const float* xs, const float* ys, const float* zs, int n,
                                                               float qx, float qy, float qz, float r2, float* ox,
                                                               float* oy, float* oz) {
  const __m512 vqx = _mm512_set1_ps(qx), vqy = _mm512_set1_ps(qy), vqz = _mm512_set1_ps(qz), vr2 = _mm512_set1_ps(r2);
  int k = 0;
  for (int j = 0; j < n; j += 16) {
    const __mmask16 live = n - j >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << (n - j)) - 1u);
    const __m512 dx = _mm512_sub_ps(_mm512_maskz_loadu_ps(live, xs + j), vqx);
    const __m512 dy = _mm512_sub_ps(_mm512_maskz_loadu_ps(live, ys + j), vqy);
    const __m512 dz = _mm512_sub_ps(_mm512_maskz_loadu_ps(live, zs + j), vqz);
    const __m512 d2 = _mm512_fmadd_ps(dz, dz, _mm512_fmadd_ps(dy, dy, _mm512_mul_ps(dx, dx)));
    const __mmask16 in = _mm512_mask_cmp_ps_mask(live, d2, vr2, _CMP_LE_OQ);
    if (!in) continue;
    _mm512_storeu_ps(ox + k, _mm512_maskz_compress_ps(in, dx));
    _mm512_storeu_ps(oy + k, _mm512_maskz_compress_ps(in, dy));
    _mm512_storeu_ps(oz + k, _mm512_maskz_compress_ps(in, dz));
    k += __builtin_popcount(static_cast<unsigned>(in));
  }
  return k;
}

const bool kHaveAvx2Fma = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
const bool kHaveAvx512F = __builtin_cpu_supports("avx512f");

int neighboursWithin(const float* xs, const float* ys, const float* zs, int n, float qx, float qy, float qz, float r2,
                     float* ox, float* oy, float* oz) {
  if (kHaveAvx512F) return neighboursWithinAvx512(xs, ys, zs, n, qx, qy, qz, r2, ox, oy, oz);
  return kHaveAvx2Fma ? neighboursWithinAvx2(xs, ys, zs, n, qx, qy, qz, r2, ox, oy, oz)
                      : neighboursWithinScalar(xs, ys, zs, n, qx, qy, qz, r2, ox, oy, oz);
}

__attribute__((target("avx2"))) inline float hsum(__m256 v) {
  const __m128 s4 = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  const __m128 s2 = _mm_add_ps(s4, _mm_movehl_ps(s4, s4));
  return _mm_cvtss_f32(_mm_add_ss(s2, _mm_shuffle_ps(s2, s2, 1)));
}

// The lane sums of 8 vectors at once (an add tree over the transposed block): out[i] = sum of v[i].
__attribute__((target("avx2"))) inline __m256 hsum8(const __m256* v) {
  const __m256 t0 = _mm256_hadd_ps(v[0], v[1]), t1 = _mm256_hadd_ps(v[2], v[3]);
  const __m256 t2 = _mm256_hadd_ps(v[4], v[5]), t3 = _mm256_hadd_ps(v[6], v[7]);
  const __m256 u0 = _mm256_hadd_ps(t0, t1), u1 = _mm256_hadd_ps(t2, t3);
  return _mm256_add_ps(_mm256_permute2f128_ps(u0, u1, 0x20), _mm256_permute2f128_ps(u0, u1, 0x31));
}

// Lane sums of n vectors added to out[0..n) (double).
__attribute__((target("avx2"))) inline void addLaneSums(const __m256* v, int n, double* out) {
  for (int g = 0; g < n; g += 8) {
    __m256 block[8];
    for (int i = 0; i < 8; ++i) block[i] = g + i < n ? v[g + i] : _mm256_setzero_ps();
    alignas(32) float sums[8];
    _mm256_store_ps(sums, hsum8(block));
    for (int i = 0; i < 8 && g + i < n; ++i) out[g + i] += sums[i];
  }
}

// exp(x) for x <= 0 (8 lanes): 2^n * p(r), x = n ln2 + r, |r| <= ln2 / 2; relative error < 2e-7.
__attribute__((target("avx2,fma"))) inline __m256 exp256(__m256 x) {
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

// Weighted quadratic-fit sums: for d = p - mean, w = exp(-|d|^2 / r2), (u, v, f) = d in the
// (u_axis / r, v_axis / r, n) frame, basis (1, v, v^2, u, uv, u^2). A's 21 entries are sums of
// w u^i v^j with i + j <= 4, of which 15 are distinct: those are kept (mono), b is sum w phi f.
struct QuadSums {
  double mono[15] = {0};  // index monomialIndex(i, j)
  double b[6] = {0};
};

// Monomials u^i v^j (i + j <= 4) by i, then j: 1, v, .., v^4, u, uv, .., uv^3, u^2, .., u^4.
constexpr int monomialIndex(int i, int j) { return 5 * i - i * (i - 1) / 2 + j; }

// The monomial of each of A's 21 upper entries (PCL's order, row by row).
constexpr std::array<int, 21> kUpperMonomial = [] {
  constexpr int u_power[6] = {0, 0, 0, 1, 1, 2}, v_power[6] = {0, 1, 2, 0, 1, 0};
  std::array<int, 21> table{};
  int t = 0;
  for (int r = 0; r < 6; ++r)
    for (int q = r; q < 6; ++q) table[t++] = monomialIndex(u_power[r] + u_power[q], v_power[r] + v_power[q]);
  return table;
}();

void quadSumsScalar(const float* dx, const float* dy, const float* dz, int k, const float* frame, float r2,
                    QuadSums& s) {
  for (int i = 0; i < k; ++i) {
    const float x = dx[i] - frame[9], y = dy[i] - frame[10], z = dz[i] - frame[11];
    const float w = std::exp(-(x * x + y * y + z * z) / r2);
    const float u = x * frame[0] + y * frame[1] + z * frame[2];
    const float v = x * frame[3] + y * frame[4] + z * frame[5];
    const float f = x * frame[6] + y * frame[7] + z * frame[8];
    float wu = w;
    for (int a = 0; a <= 4; ++a, wu *= u) {
      float wuv = wu;
      for (int b = 0; a + b <= 4; ++b, wuv *= v) s.mono[monomialIndex(a, b)] += wuv;
    }
    const float wf = w * f, phi[6] = {1.0f, v, v * v, u, u * v, u * u};
    for (int r = 0; r < 6; ++r) s.b[r] += wf * phi[r];
  }
}

// Each monomial sum is one add or multiply-add of a product already at hand (wv = w v, wu = w u,
// the degree-2 products): 30 operations per block where A's 21 entries took 36, and 21
// accumulators fit the registers where 27 spilled.
__attribute__((target("avx2,fma"))) void quadSumsAvx2(const float* dx, const float* dy, const float* dz, int k,
                                                       const float* frame, float r2, QuadSums& s) {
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
    const __m256 d2 = _mm256_fmadd_ps(z, z, _mm256_fmadd_ps(y, y, _mm256_mul_ps(x, x)));
    const __m256 w = _mm256_and_ps(exp256(_mm256_mul_ps(d2, minv)), _mm256_castsi256_ps(live));
    const __m256 u = _mm256_fmadd_ps(z, fr[2], _mm256_fmadd_ps(y, fr[1], _mm256_mul_ps(x, fr[0])));
    const __m256 v = _mm256_fmadd_ps(z, fr[5], _mm256_fmadd_ps(y, fr[4], _mm256_mul_ps(x, fr[3])));
    const __m256 f = _mm256_fmadd_ps(z, fr[8], _mm256_fmadd_ps(y, fr[7], _mm256_mul_ps(x, fr[6])));
    const __m256 wv = _mm256_mul_ps(w, v), wu = _mm256_mul_ps(w, u), wf = _mm256_mul_ps(w, f);
    const __m256 v2 = _mm256_mul_ps(v, v), uv = _mm256_mul_ps(u, v), u2 = _mm256_mul_ps(u, u);
    const __m256 wv2 = _mm256_mul_ps(wv, v), wuv = _mm256_mul_ps(wv, u), wu2 = _mm256_mul_ps(wu, u);
    acc[monomialIndex(0, 0)] = _mm256_add_ps(acc[monomialIndex(0, 0)], w);
    acc[monomialIndex(0, 1)] = _mm256_add_ps(acc[monomialIndex(0, 1)], wv);
    acc[monomialIndex(1, 0)] = _mm256_add_ps(acc[monomialIndex(1, 0)], wu);
    acc[monomialIndex(0, 2)] = _mm256_add_ps(acc[monomialIndex(0, 2)], wv2);
    acc[monomialIndex(1, 1)] = _mm256_add_ps(acc[monomialIndex(1, 1)], wuv);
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
  double sums[21] = {0};
  addLaneSums(acc, 21, sums);
  for (int t = 0; t < 15; ++t) s.mono[t] += sums[t];
  for (int t = 0; t < 6; ++t) s.b[t] += sums[15 + t];
}

// exp(x) for x <= 0, 16 lanes: the polynomial of exp256, 2^n applied by scalef.
__attribute__((target("avx512f"))) inline __m512 exp512(__m512 x) {
  x = _mm512_max_ps(x, _mm512_set1_ps(-87.0f));
  const __m512 n = _mm512_roundscale_ps(_mm512_mul_ps(x, _mm512_set1_ps(1.44269504f)),
                                        _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  const __m512 r = _mm512_fnmadd_ps(n, _mm512_set1_ps(0.693147181f), x);
  __m512 p = _mm512_set1_ps(1.0f / 720.0f);
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.0f / 120.0f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.0f / 24.0f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.0f / 6.0f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(0.5f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.0f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.0f));
  return _mm512_scalef_ps(p, n);
}

// Lane sums of n 16-lane vectors added to out[0..n): halves folded, then the 8-lane tree.
__attribute__((target("avx512f,avx2"))) inline void addLaneSums512(const __m512* v, int n, double* out) {
  __m256 half[21];
  for (int i = 0; i < n; ++i)
    half[i] = _mm256_add_ps(_mm512_castps512_ps256(v[i]), _mm512_castps512_ps256(_mm512_shuffle_f32x4(v[i], v[i], 0xEE)));
  addLaneSums(half, n, out);
}

// quadSumsAvx2 16 points at a time (the masked last block: weight 0 past k).
__attribute__((target("avx512f,avx2,fma"))) void quadSumsAvx512(const float* dx, const float* dy, const float* dz,
                                                                 int k, const float* frame, float r2, QuadSums& s) {
  __m512 fr[12];
  for (int i = 0; i < 12; ++i) fr[i] = _mm512_set1_ps(frame[i]);
  const __m512 minv = _mm512_set1_ps(-1.0f / r2);
  __m512 acc[21];
  for (auto& a : acc) a = _mm512_setzero_ps();
  for (int i = 0; i < k; i += 16) {
    const __mmask16 live = k - i >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << (k - i)) - 1u);
    const __m512 x = _mm512_sub_ps(_mm512_maskz_loadu_ps(live, dx + i), fr[9]);
    const __m512 y = _mm512_sub_ps(_mm512_maskz_loadu_ps(live, dy + i), fr[10]);
    const __m512 z = _mm512_sub_ps(_mm512_maskz_loadu_ps(live, dz + i), fr[11]);
    const __m512 d2 = _mm512_fmadd_ps(z, z, _mm512_fmadd_ps(y, y, _mm512_mul_ps(x, x)));
    const __m512 w = _mm512_maskz_mov_ps(live, exp512(_mm512_mul_ps(d2, minv)));
    const __m512 u = _mm512_fmadd_ps(z, fr[2], _mm512_fmadd_ps(y, fr[1], _mm512_mul_ps(x, fr[0])));
    const __m512 v = _mm512_fmadd_ps(z, fr[5], _mm512_fmadd_ps(y, fr[4], _mm512_mul_ps(x, fr[3])));
    const __m512 f = _mm512_fmadd_ps(z, fr[8], _mm512_fmadd_ps(y, fr[7], _mm512_mul_ps(x, fr[6])));
    const __m512 wv = _mm512_mul_ps(w, v), wu = _mm512_mul_ps(w, u), wf = _mm512_mul_ps(w, f);
    const __m512 v2 = _mm512_mul_ps(v, v), uv = _mm512_mul_ps(u, v), u2 = _mm512_mul_ps(u, u);
    const __m512 wv2 = _mm512_mul_ps(wv, v), wuv = _mm512_mul_ps(wv, u), wu2 = _mm512_mul_ps(wu, u);
    acc[monomialIndex(0, 0)] = _mm512_add_ps(acc[monomialIndex(0, 0)], w);
    acc[monomialIndex(0, 1)] = _mm512_add_ps(acc[monomialIndex(0, 1)], wv);
    acc[monomialIndex(1, 0)] = _mm512_add_ps(acc[monomialIndex(1, 0)], wu);
    acc[monomialIndex(0, 2)] = _mm512_add_ps(acc[monomialIndex(0, 2)], wv2);
    acc[monomialIndex(1, 1)] = _mm512_add_ps(acc[monomialIndex(1, 1)], wuv);
    acc[monomialIndex(2, 0)] = _mm512_add_ps(acc[monomialIndex(2, 0)], wu2);
    acc[monomialIndex(0, 3)] = _mm512_fmadd_ps(wv2, v, acc[monomialIndex(0, 3)]);
    acc[monomialIndex(1, 2)] = _mm512_fmadd_ps(wv2, u, acc[monomialIndex(1, 2)]);
    acc[monomialIndex(2, 1)] = _mm512_fmadd_ps(wu2, v, acc[monomialIndex(2, 1)]);
    acc[monomialIndex(3, 0)] = _mm512_fmadd_ps(wu2, u, acc[monomialIndex(3, 0)]);
    acc[monomialIndex(0, 4)] = _mm512_fmadd_ps(wv2, v2, acc[monomialIndex(0, 4)]);
    acc[monomialIndex(1, 3)] = _mm512_fmadd_ps(wv2, uv, acc[monomialIndex(1, 3)]);
    acc[monomialIndex(2, 2)] = _mm512_fmadd_ps(wu2, v2, acc[monomialIndex(2, 2)]);
    acc[monomialIndex(3, 1)] = _mm512_fmadd_ps(wu2, uv, acc[monomialIndex(3, 1)]);
    acc[monomialIndex(4, 0)] = _mm512_fmadd_ps(wu2, u2, acc[monomialIndex(4, 0)]);
    acc[15] = _mm512_add_ps(acc[15], wf);  // b, for phi = 1, v, v^2, u, uv, u^2
    acc[16] = _mm512_fmadd_ps(wf, v, acc[16]);
    acc[17] = _mm512_fmadd_ps(wf, v2, acc[17]);
    acc[18] = _mm512_fmadd_ps(wf, u, acc[18]);
    acc[19] = _mm512_fmadd_ps(wf, uv, acc[19]);
    acc[20] = _mm512_fmadd_ps(wf, u2, acc[20]);
  }
  double sums[21] = {0};
  addLaneSums512(acc, 21, sums);
  for (int t = 0; t < 15; ++t) s.mono[t] += sums[t];
  for (int t = 0; t < 6; ++t) s.b[t] += sums[15 + t];
}

// rawMomentsAvx2, 16 points at a time.
__attribute__((target("avx512f,avx2,fma"))) void rawMomentsAvx512(const float* dx, const float* dy, const float* dz,
                                                                   int k, double* m) {
  __m512 a[9];
  for (auto& v : a) v = _mm512_setzero_ps();
  for (int i = 0; i < k; i += 16) {
    const __mmask16 live = k - i >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << (k - i)) - 1u);
    const __m512 x = _mm512_maskz_loadu_ps(live, dx + i), y = _mm512_maskz_loadu_ps(live, dy + i),
                 z = _mm512_maskz_loadu_ps(live, dz + i);
    a[0] = _mm512_add_ps(a[0], x);
    a[1] = _mm512_add_ps(a[1], y);
    a[2] = _mm512_add_ps(a[2], z);
    a[3] = _mm512_fmadd_ps(x, x, a[3]);
    a[4] = _mm512_fmadd_ps(x, y, a[4]);
    a[5] = _mm512_fmadd_ps(x, z, a[5]);
    a[6] = _mm512_fmadd_ps(y, y, a[6]);
    a[7] = _mm512_fmadd_ps(y, z, a[7]);
    a[8] = _mm512_fmadd_ps(z, z, a[8]);
  }
  addLaneSums512(a, 9, m);
}

// Raw moments of k points (relative coordinates): sums of x, y, z, xx, xy, xz, yy, yz, zz.
void rawMomentsScalar(const float* dx, const float* dy, const float* dz, int k, double* m) {
  for (int i = 0; i < k; ++i) {
    const double x = dx[i], y = dy[i], z = dz[i];
    m[0] += x;
    m[1] += y;
    m[2] += z;
    m[3] += x * x;
    m[4] += x * y;
    m[5] += x * z;
    m[6] += y * y;
    m[7] += y * z;
    m[8] += z * z;
  }
}

__attribute__((target("avx2,fma"))) void rawMomentsAvx2(const float* dx, const float* dy, const float* dz, int k,
                                                         double* m) {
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

// c0 of A c = b (A symmetric positive definite 6x6, upper triangle in `a`, PCL's order) by an
// unrolled Cholesky of A with the constant term moved last: with A = L L^T, L y = b and
// L^T c = y, the last unknown is y_5 / L_55, so no back substitution is needed. NaN when A is
// not positive definite.
double solveC0(const double* a, const double* b) {
  static constexpr int kOld[6] = {1, 2, 3, 4, 5, 0};  // new index -> PCL's basis index
  double A[6][6];
  {
    double full[6][6];
    int t = 0;
    for (int r = 0; r < 6; ++r)
      for (int q = r; q < 6; ++q, ++t) full[r][q] = full[q][r] = a[t];
    for (int r = 0; r < 6; ++r)
      for (int q = 0; q < 6; ++q) A[r][q] = full[kOld[r]][kOld[q]];
  }
  double L[6][6] = {{0}}, inv_diag[6], y[6];
  for (int j = 0; j < 6; ++j) {
    double d = A[j][j];
    for (int k2 = 0; k2 < j; ++k2) d -= L[j][k2] * L[j][k2];
    if (!(d > 0.0)) return std::numeric_limits<double>::quiet_NaN();
    const double ljj = std::sqrt(d);
    inv_diag[j] = 1.0 / ljj;
    for (int i = j + 1; i < 6; ++i) {
      double v = A[i][j];
      for (int k2 = 0; k2 < j; ++k2) v -= L[i][k2] * L[j][k2];
      L[i][j] = v * inv_diag[j];
    }
    double v = b[kOld[j]];
    for (int k2 = 0; k2 < j; ++k2) v -= L[j][k2] * y[k2];
    y[j] = v * inv_diag[j];
  }
  return y[5] * inv_diag[5];
}

// solveC0 for 8 systems at once (system l in lane l: a[8 t + l], b[8 t + l]), with the same
// operations in the same order (no fused multiply-add), so the same c0s to the bit.
__attribute__((target("avx512f"))) void solveC0x8(const double* a, const double* b, double* c0) {
  static constexpr int kOld[6] = {1, 2, 3, 4, 5, 0};  // new index -> PCL's basis index
  // Index of (r, q) in the upper triangle, row by row.
  auto upper = [](int r, int q) { return r <= q ? 6 * r - r * (r - 1) / 2 + (q - r) : 6 * q - q * (q - 1) / 2 + (r - q); };
  const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0);
  __m512d L[6][6], inv_diag[6], y[6];
  __mmask8 not_definite = 0;
  for (int j = 0; j < 6; ++j) {
    __m512d d = _mm512_loadu_pd(a + 8 * upper(kOld[j], kOld[j]));
    for (int k2 = 0; k2 < j; ++k2) d = _mm512_sub_pd(d, _mm512_mul_pd(L[j][k2], L[j][k2]));
    not_definite |= static_cast<__mmask8>(~_mm512_cmp_pd_mask(d, zero, _CMP_GT_OQ));
    inv_diag[j] = _mm512_div_pd(one, _mm512_sqrt_pd(d));
    for (int i = j + 1; i < 6; ++i) {
      __m512d v = _mm512_loadu_pd(a + 8 * upper(kOld[i], kOld[j]));
      for (int k2 = 0; k2 < j; ++k2) v = _mm512_sub_pd(v, _mm512_mul_pd(L[i][k2], L[j][k2]));
      L[i][j] = _mm512_mul_pd(v, inv_diag[j]);
    }
    __m512d v = _mm512_loadu_pd(b + 8 * kOld[j]);
    for (int k2 = 0; k2 < j; ++k2) v = _mm512_sub_pd(v, _mm512_mul_pd(L[j][k2], y[k2]));
    y[j] = _mm512_mul_pd(v, inv_diag[j]);
  }
  const __m512d nan = _mm512_set1_pd(std::numeric_limits<double>::quiet_NaN());
  _mm512_storeu_pd(c0, _mm512_mask_mov_pd(_mm512_mul_pd(y[5], inv_diag[5]), not_definite, nan));
}

// pcl::eigen33's eigenvector of the smallest eigenvalue, with that eigenvalue (the smallest root
// of the characteristic cubic of the scaled matrix, PCL's coefficients and special cases) found
// by Newton's method instead of PCL's closed form (atan2, cos, sin): from 0, left of the smallest
// root, where the cubic is concave and increasing, the iterates rise monotonically to the root,
// quadratically once the two smallest roots are apart. The same root to rounding (PCL's closed
// form is the less accurate of the two), the same vector construction. Nearly equal smallest
// roots (slow convergence, an ill-conditioned vector) are left to pcl::eigen33 itself.
constexpr int kNewtonSteps = 16;

void smallestEigenvector(const Eigen::Matrix3d& mat, Eigen::Vector3d& eigenvector) {
  double scale = mat.cwiseAbs().maxCoeff();
  if (scale <= std::numeric_limits<double>::min()) scale = 1.0;
  Eigen::Matrix3d m = mat / scale;
  const double c0 = m(0, 0) * m(1, 1) * m(2, 2) + 2.0 * m(0, 1) * m(0, 2) * m(1, 2) - m(0, 0) * m(1, 2) * m(1, 2) -
                    m(1, 1) * m(0, 2) * m(0, 2) - m(2, 2) * m(0, 1) * m(0, 1);
  const double c1 = m(0, 0) * m(1, 1) - m(0, 1) * m(0, 1) + m(0, 0) * m(2, 2) - m(0, 2) * m(0, 2) +
                    m(1, 1) * m(2, 2) - m(1, 2) * m(1, 2);
  const double c2 = m(0, 0) + m(1, 1) + m(2, 2);
  // PCL's smallest root is 0 when |c0| < epsilon and when the closed form gives one <= 0 (c0 < 0).
  double root = 0.0;
  if (c0 >= std::numeric_limits<double>::epsilon()) {
    bool converged = false;
    for (int step = 0; step < kNewtonSteps && !converged; ++step) {
      const double f = ((root - c2) * root + c1) * root - c0;
      const double slope = (3.0 * root - 2.0 * c2) * root + c1;
      const double delta = -f / slope;
      // Quadratic convergence: a step this small leaves an error below rounding.
      converged = !(delta > 1e-9 * root);
      if (delta > 0.0) root += delta;
    }
    if (!converged) {
      double eigenvalue = 0.0;
      pcl::eigen33(mat, eigenvalue, eigenvector);
      return;
    }
  }
  m.diagonal().array() -= root;
  eigenvector = pcl::detail::getLargest3x3Eigenvector<Eigen::Vector3d>(m).vector;
}

// Shorthands for the long expressions below (lambdas would not inherit the target).
__attribute__((target("avx512f"))) inline __m512d mulPd(__m512d x, __m512d y) { return _mm512_mul_pd(x, y); }
__attribute__((target("avx512f"))) inline __m512d subPd(__m512d x, __m512d y) { return _mm512_sub_pd(x, y); }

// smallestEigenvector for 8 symmetric matrices at once (matrix l in lane l of the entries xx, xy,
// xz, yy, yz, zz: cov[8 e + l]), the same operations in the same order (no fused multiply-add):
// the scalar one is a chain of dependent divisions and square roots. Lanes whose Newton
// iteration does not converge get pcl::eigen33's vector.
__attribute__((target("avx512f"))) void smallestEigenvectorsx8(const double* cov, Eigen::Vector3d* eigenvector) {
  const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0), two = _mm512_set1_pd(2.0),
                three = _mm512_set1_pd(3.0);
  __m512d a[6];
  for (int e = 0; e < 6; ++e) a[e] = _mm512_loadu_pd(cov + 8 * e);
  __m512d scale = zero;
  for (int e = 0; e < 6; ++e) scale = _mm512_max_pd(scale, _mm512_abs_pd(a[e]));
  scale = _mm512_mask_mov_pd(scale, _mm512_cmp_pd_mask(scale, _mm512_set1_pd(std::numeric_limits<double>::min()), _CMP_LE_OQ), one);
  __m512d m00 = _mm512_div_pd(a[0], scale), m11 = _mm512_div_pd(a[3], scale), m22 = _mm512_div_pd(a[5], scale);
  const __m512d m01 = _mm512_div_pd(a[1], scale), m02 = _mm512_div_pd(a[2], scale), m12 = _mm512_div_pd(a[4], scale);
  __m512d c0 = _mm512_add_pd(mulPd(mulPd(m00, m11), m22), mulPd(mulPd(mulPd(two, m01), m02), m12));
  c0 = _mm512_sub_pd(c0, mulPd(mulPd(m00, m12), m12));
  c0 = _mm512_sub_pd(c0, mulPd(mulPd(m11, m02), m02));
  c0 = _mm512_sub_pd(c0, mulPd(mulPd(m22, m01), m01));
  __m512d c1 = _mm512_add_pd(_mm512_sub_pd(mulPd(m00, m11), mulPd(m01, m01)), mulPd(m00, m22));
  c1 = _mm512_add_pd(_mm512_sub_pd(c1, mulPd(m02, m02)), mulPd(m11, m22));
  c1 = _mm512_sub_pd(c1, mulPd(m12, m12));
  const __m512d c2 = _mm512_add_pd(_mm512_add_pd(m00, m11), m22);
  __m512d root = zero;
  __mmask8 active = _mm512_cmp_pd_mask(c0, _mm512_set1_pd(std::numeric_limits<double>::epsilon()), _CMP_GE_OQ);
  const __m512d tolerance = _mm512_set1_pd(1e-9);
  for (int step = 0; step < kNewtonSteps && active; ++step) {
    const __m512d f = _mm512_sub_pd(mulPd(_mm512_add_pd(mulPd(_mm512_sub_pd(root, c2), root), c1), root), c0);
    const __m512d slope = _mm512_add_pd(mulPd(_mm512_sub_pd(mulPd(three, root), mulPd(two, c2)), root), c1);
    const __m512d delta = _mm512_div_pd(_mm512_sub_pd(zero, f), slope);
    const __mmask8 moving = _mm512_cmp_pd_mask(delta, mulPd(tolerance, root), _CMP_GT_OQ);
    root = _mm512_mask_add_pd(root, active & _mm512_cmp_pd_mask(delta, zero, _CMP_GT_OQ), root, delta);
    active &= moving;
  }
  m00 = _mm512_sub_pd(m00, root);
  m11 = _mm512_sub_pd(m11, root);
  m22 = _mm512_sub_pd(m22, root);
  // PCL's vector: the longest of the cross products of the rows (the first one of equal lengths).
  const __m512d cross[3][3] = {
      {subPd(mulPd(m01, m12), mulPd(m02, m11)), subPd(mulPd(m02, m01), mulPd(m00, m12)), subPd(mulPd(m00, m11), mulPd(m01, m01))},
      {subPd(mulPd(m01, m22), mulPd(m02, m12)), subPd(mulPd(m02, m02), mulPd(m00, m22)), subPd(mulPd(m00, m12), mulPd(m01, m02))},
      {subPd(mulPd(m11, m22), mulPd(m12, m12)), subPd(mulPd(m12, m02), mulPd(m01, m22)), subPd(mulPd(m01, m12), mulPd(m11, m02))}};
  __m512d length[3];
  for (int i = 0; i < 3; ++i)
    length[i] = _mm512_sqrt_pd(_mm512_add_pd(_mm512_add_pd(mulPd(cross[i][0], cross[i][0]), mulPd(cross[i][1], cross[i][1])),
                                             mulPd(cross[i][2], cross[i][2])));
  __m512d best[3] = {cross[0][0], cross[0][1], cross[0][2]}, best_length = length[0];
  for (int i = 1; i < 3; ++i) {
    const __mmask8 longer = _mm512_cmp_pd_mask(length[i], best_length, _CMP_GT_OQ);
    for (int j = 0; j < 3; ++j) best[j] = _mm512_mask_mov_pd(best[j], longer, cross[i][j]);
    best_length = _mm512_mask_mov_pd(best_length, longer, length[i]);
  }
  alignas(64) double out[3][8];
  for (int j = 0; j < 3; ++j) _mm512_store_pd(out[j], _mm512_div_pd(best[j], best_length));
  for (int l = 0; l < 8; ++l) {
    if (active & (1u << l)) {
      Eigen::Matrix3d mat;
      mat << cov[l], cov[8 + l], cov[16 + l], cov[8 + l], cov[24 + l], cov[32 + l], cov[16 + l], cov[32 + l], cov[40 + l];
      double eigenvalue = 0.0;
      pcl::eigen33(mat, eigenvalue, eigenvector[l]);
    } else {
      eigenvector[l] = Eigen::Vector3d(out[0][l], out[1][l], out[2][l]);
    }
  }
}

// pcl::MovingLeastSquares' projection of one point (MLSResult::computeMLSSurface +
// projectQueryPoint, SIMPLE): plane of the unweighted centroid and covariance of the k
// neighbours (coordinates relative to the query, which is among them), the query projected on
// it; for order 2, plus c0 of the Gaussian-weighted (exp(-d^2 / r^2)) quadratic fit of the
// heights over that plane. Coordinates relative to the query; the fit's system is solved by the
// caller (FitBatch), many at once.
struct MlsPlane {
  Eigen::Vector3d mean;    // the query projected on the plane
  Eigen::Vector3d normal;  // the plane's unit normal
  bool fit = false;        // the quadratic fit's sums (qs) are to be solved: c0 along the normal
  QuadSums qs;
};

// Centroid and covariance of k points (relative coordinates).
void planeMoments(const float* dx, const float* dy, const float* dz, int k, Eigen::Vector3d& c, Eigen::Matrix3d& cov) {
  double m[9] = {0};
  if (kHaveAvx512F && kHaveAvx2Fma)
    rawMomentsAvx512(dx, dy, dz, k, m);
  else if (kHaveAvx2Fma)
    rawMomentsAvx2(dx, dy, dz, k, m);
  else
    rawMomentsScalar(dx, dy, dz, k, m);
  c = Eigen::Vector3d(m[0] / k, m[1] / k, m[2] / k);
  cov << m[3] / k, m[4] / k, m[5] / k, m[4] / k, m[6] / k, m[7] / k, m[5] / k, m[7] / k, m[8] / k;
  cov -= c * c.transpose();
}

// The rest of the projection, given the centroid c and the covariance's smallest eigenvector n.
void mlsPlane(const float* dx, const float* dy, const float* dz, int k, int order, double r2, const Eigen::Vector3d& c,
              const Eigen::Vector3d& n, MlsPlane& out) {
  out.fit = false;
  out.normal = n;
  if (!n.allFinite()) {  // PCL keeps the input point
    out.mean = Eigen::Vector3d::Zero();
    return;
  }
  // The query (origin) projected on the plane through c.
  out.mean = c.dot(n) * n;
  if (order < 2 || k < 6) return;
  // u, v scaled by 1 / r for a well-conditioned fit in float; c0 (the value at the origin) does
  // not depend on the scale nor on the rotation of (u, v) in the plane.
  const Eigen::Vector3d& mean = out.mean;
  const double inv_r = 1.0 / std::sqrt(r2);
  const Eigen::Vector3d v_axis = n.unitOrthogonal() * inv_r, u_axis = n.cross(n.unitOrthogonal()) * inv_r;
  const float frame[12] = {static_cast<float>(u_axis.x()), static_cast<float>(u_axis.y()), static_cast<float>(u_axis.z()),
                           static_cast<float>(v_axis.x()), static_cast<float>(v_axis.y()), static_cast<float>(v_axis.z()),
                           static_cast<float>(n.x()),      static_cast<float>(n.y()),      static_cast<float>(n.z()),
                           static_cast<float>(mean.x()),   static_cast<float>(mean.y()),   static_cast<float>(mean.z())};
  out.qs = QuadSums();
  if (kHaveAvx512F && kHaveAvx2Fma)
    quadSumsAvx512(dx, dy, dz, k, frame, static_cast<float>(r2), out.qs);
  else if (kHaveAvx2Fma)
    quadSumsAvx2(dx, dy, dz, k, frame, static_cast<float>(r2), out.qs);
  else
    quadSumsScalar(dx, dy, dz, k, frame, static_cast<float>(r2), out.qs);
  out.fit = true;
}

// The quadratic fits of up to 8 queries, solved together (solveC0x8): the scalar solve is a
// chain of dependent square roots and divisions, 8 lanes run 8 chains in the time of one.
class FitBatch {
 public:
  static constexpr int kLanes = 8;
  bool full() const { return size_ == kLanes; }
  bool empty() const { return size_ == 0; }
  void add(const MlsPlane& plane, int index) {
    for (int t = 0; t < 21; ++t) a_[t * kLanes + size_] = plane.qs.mono[kUpperMonomial[t]];
    for (int t = 0; t < 6; ++t) b_[t * kLanes + size_] = plane.qs.b[t];
    mean_[size_] = plane.mean;
    normal_[size_] = plane.normal;
    index_[size_] = index;
    ++size_;
  }
  // Solves the batch; emit(index, offset) gets each query's projection relative to the query.
  template <typename Emit>
  void solve(Emit emit) {
    double c0[kLanes];
    if (kHaveAvx512F) {
      for (int l = size_; l < kLanes; ++l) copyLane(0, l);  // unused lanes: a copy of a real system
      solveC0x8(a_, b_, c0);
    } else {
      for (int l = 0; l < size_; ++l) {
        double a[21], b[6];
        for (int t = 0; t < 21; ++t) a[t] = a_[t * kLanes + l];
        for (int t = 0; t < 6; ++t) b[t] = b_[t * kLanes + l];
        c0[l] = solveC0(a, b);
      }
    }
    for (int l = 0; l < size_; ++l)
      emit(index_[l], std::isfinite(c0[l]) ? Eigen::Vector3d(mean_[l] + c0[l] * normal_[l]) : mean_[l]);
    size_ = 0;
  }

 private:
  void copyLane(int from, int to) {
    for (int t = 0; t < 21; ++t) a_[t * kLanes + to] = a_[t * kLanes + from];
    for (int t = 0; t < 6; ++t) b_[t * kLanes + to] = b_[t * kLanes + from];
  }
  double a_[21 * kLanes];
  double b_[6 * kLanes];
  Eigen::Vector3d mean_[kLanes], normal_[kLanes];
  int index_[kLanes];
  int size_ = 0;
};

// Up to 8 queries whose planes are found together (smallestEigenvectorsx8): their neighbours
// (relative to the query), centroids and covariances; then each one's fit goes to a FitBatch.
class PlaneBatch {
 public:
  static constexpr int kLanes = 8;
  bool full() const { return size_ == kLanes; }
  bool empty() const { return size_ == 0; }
  // Buffers of n + 16 floats for the next query's neighbours.
  float* nextX(int n) { return grow(x_[size_], n); }
  float* nextY(int n) { return grow(y_[size_], n); }
  float* nextZ(int n) { return grow(z_[size_], n); }
  // The next query: k neighbours in the buffers above, point index `index`.
  void add(int k, int index) {
    Eigen::Matrix3d cov;
    planeMoments(x_[size_].data(), y_[size_].data(), z_[size_].data(), k, centroid_[size_], cov);
    const double entries[6] = {cov(0, 0), cov(0, 1), cov(0, 2), cov(1, 1), cov(1, 2), cov(2, 2)};
    for (int e = 0; e < 6; ++e) cov_[e * kLanes + size_] = entries[e];
    k_[size_] = k;
    index_[size_] = index;
    ++size_;
  }
  // The planes of the batch; fits go to `fits` (solved when full), planes alone to emit.
  template <typename Emit>
  void solve(int order, double r2, FitBatch& fits, Emit emit) {
    Eigen::Vector3d normal[kLanes];
    if (kHaveAvx512F) {
      for (int l = size_; l < kLanes; ++l)  // unused lanes: a copy of a real matrix
        for (int e = 0; e < 6; ++e) cov_[e * kLanes + l] = cov_[e * kLanes];
      smallestEigenvectorsx8(cov_, normal);
    } else {
      for (int l = 0; l < size_; ++l) {
        const double* c = cov_ + l;
        Eigen::Matrix3d cov;
        cov << c[0], c[8], c[16], c[8], c[24], c[32], c[16], c[32], c[40];
        smallestEigenvector(cov, normal[l]);
      }
    }
    MlsPlane plane;
    for (int l = 0; l < size_; ++l) {
      mlsPlane(x_[l].data(), y_[l].data(), z_[l].data(), k_[l], order, r2, centroid_[l], normal[l], plane);
      if (plane.fit) {
        fits.add(plane, index_[l]);
        if (fits.full()) fits.solve(emit);
      } else {
        emit(index_[l], plane.mean);
      }
    }
    size_ = 0;
  }

 private:
  static float* grow(std::vector<float>& v, int n) {
    if (v.size() < static_cast<std::size_t>(n) + 16) v.resize(static_cast<std::size_t>(n) + 16);
    return v.data();
  }
  std::vector<float> x_[kLanes], y_[kLanes], z_[kLanes];
  double cov_[6 * kLanes];
  Eigen::Vector3d centroid_[kLanes];
  int k_[kLanes];
  int index_[kLanes];
  int size_ = 0;
};

}  // namespace

void mlsGrid(const Cloud& in, double radius, int order, Cloud& out) {
  out.clear();
  out.header = in.header;
  out.height = 1;
  out.is_dense = true;
  if (in.empty()) {
    out.width = 0;
    return;
  }
  const std::size_t n = in.size();
  CellGrid grid(in, radius);
  std::vector<float> xs(n), ys(n), zs(n);
  for (std::size_t s2 = 0; s2 < n; ++s2) {
    const auto& p = in[grid.point(static_cast<int>(s2))];
    xs[s2] = p.x;
    ys[s2] = p.y;
    zs[s2] = p.z;
  }
  const float r2 = static_cast<float>(radius * radius);
  std::vector<float> cx, cy, cz;
  std::vector<Point> projected(n);
  std::vector<char> keep(n, 0);
  // Projection d of point idx (relative to it) -> projected[idx].
  auto emit = [&](int idx, const Eigen::Vector3d& d) {
    const auto& p = in[idx];
    projected[idx] = Point(static_cast<float>(p.x + d.x()), static_cast<float>(p.y + d.y()), static_cast<float>(p.z + d.z()));
    keep[idx] = 1;
  };
  PlaneBatch planes;
  FitBatch fits;
  for (std::size_t ci = 0; ci < grid.cells(); ++ci) {
    const Eigen::Vector3i home = grid.cellCoord(static_cast<int>(ci));
    cx.clear();
    cy.clear();
    cz.clear();
    for (int r = 0; r <= 1; ++r)
      for (const auto& off : ring(r)) {
        const int c = grid.find(home + off);
        if (c < 0) continue;
        cx.insert(cx.end(), xs.begin() + grid.begin(c), xs.begin() + grid.end(c));
        cy.insert(cy.end(), ys.begin() + grid.begin(c), ys.begin() + grid.end(c));
        cz.insert(cz.end(), zs.begin() + grid.begin(c), zs.begin() + grid.end(c));
      }
    const int m = static_cast<int>(cx.size());
    for (int slot = grid.begin(static_cast<int>(ci)); slot < grid.end(static_cast<int>(ci)); ++slot) {
      const float qx = xs[slot], qy = ys[slot], qz = zs[slot];
      const int k = neighboursWithin(cx.data(), cy.data(), cz.data(), m, qx, qy, qz, r2, planes.nextX(m),
                                     planes.nextY(m), planes.nextZ(m));
      if (k < 3) continue;  // PCL drops a point with fewer than 3 neighbours
      planes.add(k, grid.point(slot));
      if (planes.full()) planes.solve(order, radius * radius, fits, emit);
    }
  }
  if (!planes.empty()) planes.solve(order, radius * radius, fits, emit);
  if (!fits.empty()) fits.solve(emit);
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    if (keep[i]) out.push_back(projected[i]);
  out.width = static_cast<std::uint32_t>(out.size());
}

namespace {

// Points with |a x + b y + c z + d| < t (the strict test of PCL's plane model), vectorized.
std::size_t countPlaneScalar(const float* xs, const float* ys, const float* zs, std::size_t n, const float* pl,
                             float t) {
  std::size_t c = 0;
  for (std::size_t i = 0; i < n; ++i) c += std::fabs(pl[0] * xs[i] + pl[1] * ys[i] + pl[2] * zs[i] + pl[3]) < t;
  return c;
}

__attribute__((target("avx2"))) std::size_t countPlaneAvx2(const float* xs, const float* ys, const float* zs,
                                                           std::size_t n, const float* pl, float t) {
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
  return count + countPlaneScalar(xs + i, ys + i, zs + i, n - i, pl, t);
}

}  // namespace

bool groundPlaneFast(const Cloud::ConstPtr& in, const GroundConfig& config, const Eigen::Vector3f& up,
                     Eigen::Vector4f& plane, std::vector<int>& inliers) {
  inliers.clear();
  const std::size_t n = in->size();
  if (n < 3 || n < static_cast<std::size_t>(config.min_inliers)) return false;
  // PCL's RANSAC (pcl::RandomSampleConsensus::computeModel, as pcl::SACSegmentation runs it):
  // PCL's plane model draws the samples (its seeded generator: the same hypotheses, in the same
  // order) and computes their coefficients; only the inlier count is ours, vectorized.
  pcl::SampleConsensusModelPlane<Point> model(in, false);
  std::vector<float> xs(n), ys(n), zs(n);
  for (std::size_t i = 0; i < n; ++i) {
    xs[i] = (*in)[i].x;
    ys[i] = (*in)[i].y;
    zs[i] = (*in)[i].z;
  }
  const float thr = static_cast<float>(config.distance_threshold);
  const double log_probability = std::log(1.0 - config.probability);
  const double one_over_indices = 1.0 / static_cast<double>(n);
  const unsigned max_skip = static_cast<unsigned>(config.max_iterations) * 10;
  double k = std::numeric_limits<double>::max();
  std::size_t best = 0;
  int iterations = 0;
  unsigned skipped = 0;
  pcl::Indices selection, best_selection;
  Eigen::VectorXf coeff(4), best_coeff(4);
  while (true) {
    model.getSamples(iterations, selection);
    if (selection.empty()) break;
    if (!model.computeModelCoefficients(selection, coeff)) {
      if (++skipped < max_skip) continue;
      break;
    }
    const float pl[4] = {coeff[0], coeff[1], coeff[2], coeff[3]};
    const std::size_t cnt = kHaveAvx2 ? countPlaneAvx2(xs.data(), ys.data(), zs.data(), n, pl, thr)
                                      : countPlaneScalar(xs.data(), ys.data(), zs.data(), n, pl, thr);
    if (cnt > best) {
      best = cnt;
      best_selection = selection;
      best_coeff = coeff;
      const double w = static_cast<double>(best) * one_over_indices;
      double p_outliers = 1.0 - std::pow(w, static_cast<double>(selection.size()));
      p_outliers = std::max(std::numeric_limits<double>::epsilon(), p_outliers);
      p_outliers = std::min(1.0 - std::numeric_limits<double>::epsilon(), p_outliers);
      k = log_probability / std::log(p_outliers);
    }
    ++iterations;
    if (iterations > k || iterations > config.max_iterations) break;
  }
  if (best_selection.empty()) return false;
  // pcl::SACSegmentation's refinement: least-squares plane of the inliers, then its inliers.
  pcl::Indices idx;
  model.selectWithinDistance(best_coeff, config.distance_threshold, idx);
  Eigen::VectorXf refined(4);
  model.optimizeModelCoefficients(idx, best_coeff, refined);
  model.selectWithinDistance(refined, config.distance_threshold, idx);
  if (idx.size() < static_cast<std::size_t>(std::max(config.min_inliers, 3))) return false;
  plane = Eigen::Vector4f(refined[0], refined[1], refined[2], refined[3]);
  const float len = plane.head<3>().norm();
  if (!(len > 0.0f) || !std::isfinite(len)) return false;
  plane /= len;
  if (plane.head<3>().dot(up) < 0.0f) plane = -plane;
  inliers.assign(idx.begin(), idx.end());
  std::sort(inliers.begin(), inliers.end());
  return true;
}

void clustersGrid(const Cloud& in, double tolerance, Clusters& clusters) {
  clusters.clear();
  const std::size_t n = in.size();
  if (n == 0) return;
  // Cells of edge tol / sqrt(3): all points of one cell are within the tolerance of each other.
  const double cell = tolerance / std::sqrt(3.0) * (1.0 - 1e-6);
  CellGrid grid(in, cell);
  const std::size_t nc = grid.cells();
  std::vector<int> parent(nc);
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int a) {
    while (parent[a] != a) {
      parent[a] = parent[parent[a]];
      a = parent[a];
    }
    return a;
  };
  // Forward neighbour offsets (half of the 5x5x5 block) whose cells can hold points within tol.
  static const std::vector<Eigen::Vector3i> forward = [] {
    std::vector<Eigen::Vector3i> v;
    for (int z = -2; z <= 2; ++z)
      for (int y = -2; y <= 2; ++y)
        for (int x = -2; x <= 2; ++x) {
          const Eigen::Vector3i o(x, y, z);
          if (o == Eigen::Vector3i::Zero()) continue;
          if (z < 0 || (z == 0 && (y < 0 || (y == 0 && x < 0)))) continue;
          v.push_back(o);
        }
    return v;
  }();
  const float tol2 = static_cast<float>(tolerance * tolerance);
  for (std::size_t ci = 0; ci < nc; ++ci) {
    const Eigen::Vector3i home = grid.cellCoord(static_cast<int>(ci));
    for (const auto& off : forward) {
      const int c = grid.find(home + off);
      if (c < 0) continue;
      int ra = root(static_cast<int>(ci)), rb = root(c);
      if (ra == rb) continue;
      bool linked = false;
      for (int s = grid.begin(static_cast<int>(ci)); s < grid.end(static_cast<int>(ci)) && !linked; ++s) {
        const Eigen::Vector3f p = in[grid.point(s)].getVector3fMap();
        for (int t = grid.begin(c); t < grid.end(c); ++t)
          if ((in[grid.point(t)].getVector3fMap() - p).squaredNorm() <= tol2) {
            linked = true;
            break;
          }
      }
      if (linked) parent[std::max(ra, rb)] = std::min(ra, rb);
    }
  }
  std::vector<int> label(nc, -1);
  int next = 0;
  for (std::size_t ci = 0; ci < nc; ++ci) {
    const int r = root(static_cast<int>(ci));
    if (label[r] < 0) label[r] = next++;
  }
  clusters.assign(next, {});
  for (std::size_t ci = 0; ci < nc; ++ci) {
    auto& dst = clusters[label[root(static_cast<int>(ci))]];
    for (int s = grid.begin(static_cast<int>(ci)); s < grid.end(static_cast<int>(ci)); ++s) dst.push_back(grid.point(s));
  }
  canonicalOrder(clusters);
}

}  // namespace stages
}  // namespace orchard_pcp
