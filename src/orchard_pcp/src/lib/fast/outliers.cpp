// The statistical outlier filter of the fast configuration: exact k nearest neighbours from a
// voxel hash (rings of cells until the k-th distance is provably final), then
// pcl::StatisticalOutlierRemoval's statistic.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "cell_grid.h"
#include "kernels.h"
#include "orchard_pcp/stages.h"
#include "select.h"

namespace orchard_pcp {
namespace stages {
namespace {

using fast::CellGrid;
using fast::Kernels;

// Scratch of the queries, reused from one to the next; guess: the previous query's k-th squared
// distance (neighbouring queries have about the same).
struct KnnScratch {
  std::vector<float> d2, buf, pre;
  float guess = 0.0f;
};

// The want-th smallest squared distance from q among the candidates, and the sum of the square
// roots of the `want` smallest; false when there are fewer than `want` candidates.
bool nearestAmong(const Kernels& kern, const std::vector<float>& cx, const std::vector<float>& cy,
                  const std::vector<float>& cz, const Eigen::Vector3f& q, int want, KnnScratch& s, float& kth,
                  double& sum) {
  const int m = static_cast<int>(cx.size());
  s.d2.resize(static_cast<std::size_t>(m));
  kern.squared_distances(cx.data(), cy.data(), cz.data(), m, q.x(), q.y(), q.z(), s.d2.data());
  if (m < want) return false;
  // First the candidates within 1.26 x the previous query's k-th distance: when `want` of them
  // pass, the `want` nearest are among them.
  int passed = 0;
  if (s.guess > 0.0f && m > 3 * want) {
    s.pre.resize(static_cast<std::size_t>(m) + 16);
    passed = kern.compact_below(s.d2.data(), m, s.guess * 1.6f, s.pre.data());
  }
  if (passed >= want)
    kth = fast::selectSmallestIn(kern, s.pre.data(), passed, want, s.guess, s.buf);
  else
    kth = fast::selectSmallest(kern, s.d2.data(), m, want, s.guess, s.buf, s.pre);
  sum = kern.sum_sqrt(s.buf.data(), want);
  return true;
}

// All points of the cloud as candidates of query q (small clouds, and the rare query whose rings
// of cells grow too far): the sum of the square roots of the `want` smallest squared distances.
double bruteSqrtSum(const Kernels& kern, const Cloud& in, const Eigen::Vector3f& q, int want, KnnScratch& s) {
  const std::size_t n = in.size();
  s.d2.resize(n);
  for (std::size_t j = 0; j < n; ++j) s.d2[j] = (in[j].getVector3fMap() - q).squaredNorm();
  fast::selectSmallest(kern, s.d2.data(), static_cast<int>(n), want, s.guess, s.buf, s.pre);
  return kern.sum_sqrt(s.buf.data(), want);
}

// Cell edge: about the radius holding `want` points, so that the 27 cells around a point hold
// its neighbours. Starts from the bounding box density (or the known spacing: the voxel leaf),
// refined on the occupied cells.
std::unique_ptr<CellGrid> knnGrid(const Cloud& in, int want, double spacing) {
  const std::size_t n = in.size();
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  for (const auto& p : in.points) {
    lo = lo.cwiseMin(p.getVector3fMap());
    hi = hi.cwiseMax(p.getVector3fMap());
  }
  const double volume = std::max(1e-9, static_cast<double>((hi - lo).cwiseMax(0.01f).prod()));
  double cell = std::max(1e-3, std::cbrt(volume / static_cast<double>(n) * want));
  // Points lie on surfaces: with a known spacing, about want / 2.5 per cell.
  if (spacing > 0.0) cell = std::max(1e-3, spacing * std::sqrt(want / 2.5));
  std::unique_ptr<CellGrid> grid;
  for (int iter = 0; iter < 3; ++iter) {
    grid.reset(new CellGrid(in, cell));
    const double per_cell = static_cast<double>(n) / static_cast<double>(grid->cells());
    const double target = want / 2.5;
    if (per_cell > 0.6 * target && per_cell < 1.8 * target) break;
    cell *= std::sqrt(target / per_cell);  // count ~ cell^2 on surfaces
    cell = std::max(cell, 1e-3);
  }
  return grid;
}

constexpr int kMaxRings = 12;

// The mean distances of the points of one cell: candidates from the 27 cells around it, one more
// ring whenever a query's k-th distance could still be beaten from outside the rings gathered.
void knnOfCell(const Kernels& kern, const Cloud& in, const CellGrid& g, const fast::SoaPoints& pts, int ci, int k,
               int want, KnnScratch& s, std::vector<float>& mean_distance) {
  thread_local std::vector<float> cx, cy, cz;
  const Eigen::Vector3i home = g.cellCoord(ci);
  const Eigen::Vector3f c0 = g.corner(home);
  const float sz = static_cast<float>(g.cell());
  cx.clear();
  cy.clear();
  cz.clear();
  fast::gatherRings(g, pts, home, 0, 1, cx, cy, cz);
  int rings = 1;
  for (int slot = g.begin(ci); slot < g.end(ci); ++slot) {
    const Eigen::Vector3f q(pts.x[slot], pts.y[slot], pts.z[slot]);
    const Eigen::Vector3f a = q - c0;
    const float face = std::min(a.minCoeff(), sz - a.maxCoeff());
    float kth = 0.0f;
    double sum = 0.0;
    bool exact = true;
    while (true) {
      const bool all = cx.size() >= in.size();
      const float bound = face + static_cast<float>(rings) * sz;
      if ((nearestAmong(kern, cx, cy, cz, q, want, s, kth, sum) && kth <= bound * bound) || all) break;
      if (rings >= kMaxRings) {
        exact = false;
        break;
      }
      fast::gatherRings(g, pts, home, rings + 1, rings + 1, cx, cy, cz);
      ++rings;
    }
    if (!exact) sum = bruteSqrtSum(kern, in, q, want, s);
    // The query's own 0 is among the `want` values: the mean is over its k neighbours.
    mean_distance[g.point(slot)] = static_cast<float>(sum / k);
  }
}

}  // namespace

void meanKnnDistances(const Cloud& in, int k, std::vector<float>& mean_distance, double spacing) {
  const std::size_t n = in.size();
  mean_distance.assign(n, 0.0f);
  if (n == 0) return;
  const Kernels& kern = fast::kernels();
  const int want = std::min<int>(k + 1, static_cast<int>(n));  // the query point itself included
  KnnScratch scratch;
  if (n <= 1024) {
    for (std::size_t i = 0; i < n; ++i)
      mean_distance[i] = static_cast<float>(bruteSqrtSum(kern, in, in[i].getVector3fMap(), want, scratch) / k);
    return;
  }
  const std::unique_ptr<CellGrid> grid = knnGrid(in, want, spacing);
  const fast::SoaPoints pts(in, *grid);
  for (std::size_t ci = 0; ci < grid->cells(); ++ci)
    knnOfCell(kern, in, *grid, pts, static_cast<int>(ci), k, want, scratch, mean_distance);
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

}  // namespace stages
}  // namespace orchard_pcp
