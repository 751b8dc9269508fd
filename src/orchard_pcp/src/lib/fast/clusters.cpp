// The Euclidean clustering of the fast configuration: connected components of the tolerance
// graph by union-find over a grid of cells of tolerance / sqrt(3) (every pair of points in one cell
// is linked), exactly pcl::EuclideanClusterExtraction's clusters.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "cell_grid.h"
#include "orchard_pcp/stages.h"

namespace orchard_pcp {
namespace stages {

void clustersGrid(const Cloud& in, double tolerance, Clusters& clusters) {
  clusters.clear();
  const std::size_t n = in.size();
  if (n == 0) return;
  // Cells of edge tol / sqrt(3): all points of one cell are within the tolerance of each other.
  const double cell = tolerance / std::sqrt(3.0) * (1.0 - 1e-6);
  const fast::CellGrid grid(in, cell);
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
