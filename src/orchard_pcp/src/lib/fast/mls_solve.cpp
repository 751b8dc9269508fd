// The small solves of the fast MLS, in double: c0 of the quadratic fit and the plane's normal.
#include "mls_solve.h"

#include <pcl/common/eigen.h>

#include <cmath>
#include <limits>

namespace orchard_pcp {
namespace stages {
namespace fast {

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

}  // namespace fast
}  // namespace stages
}  // namespace orchard_pcp
