// The fast stages' spatial index: no k-d tree, points bucketed once into a hashed grid of cubic
// cells (radix-sorted keys); a query visits cells in rings around its own cell until its answer
// is exact.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "orchard_pcp/pipeline.h"

namespace orchard_pcp {
namespace stages {
namespace fast {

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
  CellGrid(const Cloud& cloud, double cell);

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
  void buildHash();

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
// thread, valid until the next call).
const std::vector<Eigen::Vector3i>& ring(int r);

// The points of the grid's cells in cell order, as three coordinate arrays (SoA).
struct SoaPoints {
  std::vector<float> x, y, z;
  SoaPoints(const Cloud& cloud, const CellGrid& grid);
};

// The points of the cells at rings r_from..r_to around `home` appended to cx, cy, cz.
void gatherRings(const CellGrid& grid, const SoaPoints& pts, const Eigen::Vector3i& home, int r_from, int r_to,
                 std::vector<float>& cx, std::vector<float>& cy, std::vector<float>& cz);

}  // namespace fast
}  // namespace stages
}  // namespace orchard_pcp
