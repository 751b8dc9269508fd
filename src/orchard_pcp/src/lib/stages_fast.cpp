// Grid implementations of the voxel grid, the outlier statistic, MLS and Euclidean clustering.
// No k-d tree: points are bucketed once into a hashed grid of cells (radix-sorted keys), and
// every query visits cells in rings around its own cell until the answer is exact.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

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
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
    for (const auto& p : cloud.points) lo = lo.cwiseMin(p.getVector3fMap());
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

// Offsets with Chebyshev norm exactly r.
const std::vector<Eigen::Vector3i>& ring(int r) {
  static std::vector<std::vector<Eigen::Vector3i>> rings;
  while (static_cast<int>(rings.size()) <= r) {
    const int q = static_cast<int>(rings.size());
    std::vector<Eigen::Vector3i> v;
    for (int z = -q; z <= q; ++z)
      for (int y = -q; y <= q; ++y)
        for (int x = -q; x <= q; ++x)
          if (std::max(std::abs(x), std::max(std::abs(y), std::abs(z))) == q) v.emplace_back(x, y, z);
    rings.push_back(v);
  }
  return rings[r];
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

void meanKnnDistances(const Cloud& in, int k, std::vector<float>& mean_distance) {
  const std::size_t n = in.size();
  mean_distance.assign(n, 0.0f);
  if (n == 0) return;
  const int want = std::min<int>(k + 1, static_cast<int>(n));  // the query point itself included
  // Cell edge: about the radius holding k neighbours at the cloud's mean density.
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  for (const auto& p : in.points) {
    lo = lo.cwiseMin(p.getVector3fMap());
    hi = hi.cwiseMax(p.getVector3fMap());
  }
  const double volume = std::max(1e-9, static_cast<double>((hi - lo).cwiseMax(0.01f).prod()));
  double cell = std::cbrt(volume / static_cast<double>(n) * (k + 1)) * 0.5;
  cell = std::max(cell, 1e-3);
  CellGrid grid(in, cell);
  std::vector<float> d2;
  d2.reserve(4096);
  const float s = static_cast<float>(grid.cell());
  for (std::size_t ci = 0; ci < grid.cells(); ++ci) {
    const Eigen::Vector3i home = grid.cellCoord(static_cast<int>(ci));
    for (int slot = grid.begin(static_cast<int>(ci)); slot < grid.end(static_cast<int>(ci)); ++slot) {
      const int qi = grid.point(slot);
      const Eigen::Vector3f q = in[qi].getVector3fMap();
      const Eigen::Vector3f c0 = grid.corner(home);
      d2.clear();
      for (int r = 0;; ++r) {
        for (const auto& off : ring(r)) {
          const int c = grid.find(home + off);
          if (c < 0) continue;
          for (int t = grid.begin(c); t < grid.end(c); ++t) d2.push_back((in[grid.point(t)].getVector3fMap() - q).squaredNorm());
        }
        if (static_cast<int>(d2.size()) >= want) {
          // Every point outside the visited (2r+1)^3 block is at least `bound` away.
          const Eigen::Vector3f a = q - c0, b = c0 + Eigen::Vector3f::Constant(s) - q;
          const float bound = std::min(a.minCoeff(), b.minCoeff()) + static_cast<float>(r) * s;
          std::nth_element(d2.begin(), d2.begin() + (want - 1), d2.end());
          if (d2[want - 1] <= bound * bound) break;
          if (static_cast<int>(d2.size()) >= static_cast<int>(n)) break;  // everything visited
        } else if (static_cast<int>(d2.size()) >= static_cast<int>(n)) {
          break;
        }
      }
      double sum = 0.0;
      for (int t = 0; t < want; ++t) sum += std::sqrt(static_cast<double>(d2[t]));
      mean_distance[qi] = static_cast<float>(sum / k);  // the query's own 0 is in the sum
    }
  }
}

void outliersGrid(const Cloud& in, int k, double stddev_mul, Cloud& out) {
  out.clear();
  out.header = in.header;
  if (in.size() <= static_cast<std::size_t>(k)) {
    out = in;
    return;
  }
  std::vector<float> dist;
  meanKnnDistances(in, k, dist);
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

void mlsGrid(const Cloud& in, double radius, int /*order*/, Cloud& out) {
  out.clear();
  out.header = in.header;
  out.height = 1;
  out.is_dense = true;
  if (in.empty()) {
    out.width = 0;
    return;
  }
  CellGrid grid(in, radius);
  out.resize(in.size());
  const float r2 = static_cast<float>(radius * radius);
  const float inv_h2 = 1.0f / r2;  // PCL's MLS: Gaussian weight exp(-d^2 / radius^2)
  for (std::size_t ci = 0; ci < grid.cells(); ++ci) {
    const Eigen::Vector3i home = grid.cellCoord(static_cast<int>(ci));
    for (int slot = grid.begin(static_cast<int>(ci)); slot < grid.end(static_cast<int>(ci)); ++slot) {
      const int qi = grid.point(slot);
      const Eigen::Vector3f q = in[qi].getVector3fMap();
      double w_sum = 0.0;
      Eigen::Vector3d m = Eigen::Vector3d::Zero();
      Eigen::Matrix3d mm = Eigen::Matrix3d::Zero();
      int count = 0;
      for (int r = 0; r <= 1; ++r)
        for (const auto& off : ring(r)) {
          const int c = grid.find(home + off);
          if (c < 0) continue;
          for (int t = grid.begin(c); t < grid.end(c); ++t) {
            const Eigen::Vector3f d = in[grid.point(t)].getVector3fMap() - q;
            const float dd = d.squaredNorm();
            if (dd > r2) continue;
            const double w = std::exp(-static_cast<double>(dd) * inv_h2);
            const Eigen::Vector3d dv = d.cast<double>();
            w_sum += w;
            m += w * dv;
            mm += w * dv * dv.transpose();
            ++count;
          }
        }
      Eigen::Vector3f p = q;
      if (count >= 3 && w_sum > 0.0) {
        const Eigen::Vector3d mean = m / w_sum;
        const Eigen::Matrix3d cov = mm / w_sum - mean * mean.transpose();
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
        es.computeDirect(cov);
        const Eigen::Vector3d normal = es.eigenvectors().col(0);
        // q is the origin of the local frame: move it onto the plane through `mean`.
        const double off = -mean.dot(normal);
        p = q - static_cast<float>(off) * normal.cast<float>();
      }
      out[qi] = Point(p.x(), p.y(), p.z());
    }
  }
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
  static std::vector<Eigen::Vector3i> forward;
  if (forward.empty())
    for (int z = -2; z <= 2; ++z)
      for (int y = -2; y <= 2; ++y)
        for (int x = -2; x <= 2; ++x) {
          const Eigen::Vector3i o(x, y, z);
          if (o == Eigen::Vector3i::Zero()) continue;
          if (z < 0 || (z == 0 && (y < 0 || (y == 0 && x < 0)))) continue;
          forward.push_back(o);
        }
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
