// The MLS of the fast configuration: pcl::MovingLeastSquares' computation (MLSResult::
// computeMLSSurface + projectQueryPoint, SIMPLE), neighbours within the radius from a voxel hash
// instead of a k-d tree, the sums vectorized (kernels.h), the small solves in mls_solve.h.
#include <array>
#include <cmath>

#include "cell_grid.h"
#include "kernels.h"
#include "mls_solve.h"
#include "orchard_pcp/stages.h"

namespace orchard_pcp {
namespace stages {
namespace {

using fast::Kernels;
using fast::monomialIndex;
using fast::QuadSums;

// The monomial of each of A's 21 upper entries (PCL's order, row by row).
constexpr std::array<int, 21> kUpperMonomial = [] {
  constexpr int u_power[6] = {0, 0, 0, 1, 1, 2}, v_power[6] = {0, 1, 2, 0, 1, 0};
  std::array<int, 21> table{};
  int t = 0;
  for (int r = 0; r < 6; ++r)
    for (int q = r; q < 6; ++q) table[t++] = monomialIndex(u_power[r] + u_power[q], v_power[r] + v_power[q]);
  return table;
}();

// The projection of one query: the plane of the unweighted centroid and covariance of its k
// neighbours (coordinates relative to the query, which is among them), the query projected on
// it; for order 2, plus c0 of the Gaussian-weighted (exp(-d^2 / r^2)) quadratic fit of the
// heights over that plane.
struct MlsPlane {
  Eigen::Vector3d mean;    // the query projected on the plane
  Eigen::Vector3d normal;  // the plane's unit normal
  bool fit = false;        // the quadratic fit's sums (qs) are to be solved: c0 along the normal
  QuadSums qs;
};

// Centroid and covariance of k points (relative coordinates).
void planeMoments(const Kernels& kern, const float* dx, const float* dy, const float* dz, int k, Eigen::Vector3d& c,
                  Eigen::Matrix3d& cov) {
  double m[9] = {0};
  kern.raw_moments(dx, dy, dz, k, m);
  c = Eigen::Vector3d(m[0] / k, m[1] / k, m[2] / k);
  cov << m[3] / k, m[4] / k, m[5] / k, m[4] / k, m[6] / k, m[7] / k, m[5] / k, m[7] / k, m[8] / k;
  cov -= c * c.transpose();
}

// The rest of the plane, given the centroid c and the covariance's smallest eigenvector n.
void mlsPlane(const Kernels& kern, const float* dx, const float* dy, const float* dz, int k, int order, double r2,
              const Eigen::Vector3d& c, const Eigen::Vector3d& n, MlsPlane& out) {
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
  kern.quad_sums(dx, dy, dz, k, frame, static_cast<float>(r2), out.qs);
  out.fit = true;
}

// The projection of a query with k neighbours (relative to it), relative to the query.
Eigen::Vector3d projectQuery(const Kernels& kern, const float* dx, const float* dy, const float* dz, int k, int order,
                             double r2) {
  Eigen::Vector3d centroid, normal;
  Eigen::Matrix3d cov;
  planeMoments(kern, dx, dy, dz, k, centroid, cov);
  fast::smallestEigenvector(cov, normal);
  MlsPlane plane;
  mlsPlane(kern, dx, dy, dz, k, order, r2, centroid, normal, plane);
  if (!plane.fit) return plane.mean;
  double a[21];
  for (int t = 0; t < 21; ++t) a[t] = plane.qs.mono[kUpperMonomial[t]];
  const double c0 = fast::solveC0(a, plane.qs.b);
  return std::isfinite(c0) ? Eigen::Vector3d(plane.mean + c0 * plane.normal) : plane.mean;
}

// Buffers of n + 8 floats (the vector kernels store 8 at a time).
float* room(std::vector<float>& v, int n) {
  if (v.size() < static_cast<std::size_t>(n) + 8) v.resize(static_cast<std::size_t>(n) + 8);
  return v.data();
}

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
  const Kernels& kern = fast::kernels();
  const std::size_t n = in.size();
  const fast::CellGrid grid(in, radius);
  const fast::SoaPoints pts(in, grid);
  const float r2 = static_cast<float>(radius * radius);
  std::vector<float> cx, cy, cz, nx, ny, nz;
  std::vector<Point> projected(n);
  std::vector<char> keep(n, 0);
  for (std::size_t ci = 0; ci < grid.cells(); ++ci) {
    cx.clear();
    cy.clear();
    cz.clear();
    fast::gatherRings(grid, pts, grid.cellCoord(static_cast<int>(ci)), 0, 1, cx, cy, cz);
    const int m = static_cast<int>(cx.size());
    for (int slot = grid.begin(static_cast<int>(ci)); slot < grid.end(static_cast<int>(ci)); ++slot) {
      const int k = kern.neighbours_within(cx.data(), cy.data(), cz.data(), m, pts.x[slot], pts.y[slot], pts.z[slot],
                                           r2, room(nx, m), room(ny, m), room(nz, m));
      if (k < 3) continue;  // PCL drops a point with fewer than 3 neighbours
      const Eigen::Vector3d d = projectQuery(kern, nx.data(), ny.data(), nz.data(), k, order, radius * radius);
      const int idx = grid.point(slot);
      const auto& p = in[idx];
      projected[idx] = Point(static_cast<float>(p.x + d.x()), static_cast<float>(p.y + d.y()), static_cast<float>(p.z + d.z()));
      keep[idx] = 1;
    }
  }
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    if (keep[i]) out.push_back(projected[i]);
  out.width = static_cast<std::uint32_t>(out.size());
}

}  // namespace stages
}  // namespace orchard_pcp
