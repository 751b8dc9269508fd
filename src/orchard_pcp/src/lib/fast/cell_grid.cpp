#include "cell_grid.h"

#include <algorithm>
#include <limits>

namespace orchard_pcp {
namespace stages {
namespace fast {

CellGrid::CellGrid(const Cloud& cloud, double cell) : inv_(1.0f / static_cast<float>(cell)), cell_(cell) {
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
  buildHash();
}

// Open addressing: key -> cell index.
void CellGrid::buildHash() {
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

namespace {

std::vector<Eigen::Vector3i> makeRing(int q) {
  std::vector<Eigen::Vector3i> v;
  for (int z = -q; z <= q; ++z)
    for (int y = -q; y <= q; ++y)
      for (int x = -q; x <= q; ++x)
        if (std::max(std::abs(x), std::max(std::abs(y), std::abs(z))) == q) v.emplace_back(x, y, z);
  return v;
}

}  // namespace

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

SoaPoints::SoaPoints(const Cloud& cloud, const CellGrid& grid) : x(cloud.size()), y(cloud.size()), z(cloud.size()) {
  for (std::size_t s = 0; s < cloud.size(); ++s) {
    const auto& p = cloud[grid.point(static_cast<int>(s))];
    x[s] = p.x;
    y[s] = p.y;
    z[s] = p.z;
  }
}

void gatherRings(const CellGrid& grid, const SoaPoints& pts, const Eigen::Vector3i& home, int r_from, int r_to,
                 std::vector<float>& cx, std::vector<float>& cy, std::vector<float>& cz) {
  for (int r = r_from; r <= r_to; ++r)
    for (const auto& off : ring(r)) {
      const int c = grid.find(home + off);
      if (c < 0) continue;
      cx.insert(cx.end(), pts.x.begin() + grid.begin(c), pts.x.begin() + grid.end(c));
      cy.insert(cy.end(), pts.y.begin() + grid.begin(c), pts.y.begin() + grid.end(c));
      cz.insert(cz.end(), pts.z.begin() + grid.begin(c), pts.z.begin() + grid.end(c));
    }
}

}  // namespace fast
}  // namespace stages
}  // namespace orchard_pcp
