// Beyond the paper: one cluster per tree when clustering split a leafy tree in height (see header).
#include "orchard_pcp/stacked_merge.h"

#include <algorithm>
#include <limits>
#include <numeric>

namespace orchard_pcp {
namespace {

struct Extent {
  float lo[3], hi[3];  // across the view, vertical, depth (horizontal, along the view)
  bool used = false;
};

// Interval distance: 0 when they overlap.
float gapBetween(float alo, float ahi, float blo, float bhi) { return std::max({0.0f, blo - ahi, alo - bhi}); }

bool stacked(const Extent& a, const Extent& b, float gap) {
  const float wa = a.hi[0] - a.lo[0], wb = b.hi[0] - b.lo[0];
  const Extent& wide = wa >= wb ? a : b;
  const Extent& narrow = wa >= wb ? b : a;
  const float centre = 0.5f * (narrow.lo[0] + narrow.hi[0]);
  return centre >= wide.lo[0] && centre <= wide.hi[0] && gapBetween(a.lo[1], a.hi[1], b.lo[1], b.hi[1]) <= gap &&
         gapBetween(a.lo[2], a.hi[2], b.lo[2], b.hi[2]) <= gap;
}

int findRoot(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

int mergeStackedClusters(const Cloud& objects, const Eigen::Vector3f& up, double gap, int min_points,
                         stages::Clusters& clusters) {
  const Eigen::Vector3f u = up.normalized();
  const Eigen::Vector3f across = stages::acrossAxis(u);
  const Eigen::Vector3f along = u.cross(across);
  const int n = static_cast<int>(clusters.size());
  std::vector<Extent> ext(n);
  for (int c = 0; c < n; ++c) {
    Extent& e = ext[c];
    std::fill(e.lo, e.lo + 3, std::numeric_limits<float>::max());
    std::fill(e.hi, e.hi + 3, std::numeric_limits<float>::lowest());
    e.used = static_cast<int>(clusters[c].size()) >= min_points;
    if (!e.used) continue;
    for (int i : clusters[c]) {
      const Eigen::Vector3f p = objects[i].getVector3fMap();
      const float v[3] = {p.dot(across), p.dot(u), std::abs(p.dot(along))};
      for (int k = 0; k < 3; ++k) {
        e.lo[k] = std::min(e.lo[k], v[k]);
        e.hi[k] = std::max(e.hi[k], v[k]);
      }
    }
  }
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  int merges = 0;
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if (!ext[a].used || !ext[b].used || !stacked(ext[a], ext[b], static_cast<float>(gap))) continue;
      const int ra = findRoot(parent, a), rb = findRoot(parent, b);
      if (ra == rb) continue;
      parent[rb] = ra;
      ++merges;
    }
  }
  if (merges == 0) return 0;
  stages::Clusters merged;
  std::vector<int> slot(n, -1);
  for (int c = 0; c < n; ++c) {
    const int r = findRoot(parent, c);
    if (slot[r] < 0) {
      slot[r] = static_cast<int>(merged.size());
      merged.emplace_back();
    }
    auto& dst = merged[slot[r]];
    dst.insert(dst.end(), clusters[c].begin(), clusters[c].end());
  }
  // Largest first, as PCL orders its clusters.
  std::stable_sort(merged.begin(), merged.end(),
                   [](const std::vector<int>& x, const std::vector<int>& y) { return x.size() > y.size(); });
  clusters.swap(merged);
  return merges;
}

}  // namespace orchard_pcp
