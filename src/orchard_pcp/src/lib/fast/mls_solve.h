#pragma once

#include <Eigen/Core>

namespace orchard_pcp {
namespace stages {
namespace fast {

// c0 of A c = b (A symmetric positive definite 6x6, upper triangle in `a`, PCL's order) by an
// unrolled Cholesky of A with the constant term moved last: with A = L L^T, L y = b and
// L^T c = y, the last unknown is y_5 / L_55, so no back substitution is needed. NaN when A is
// not positive definite.
double solveC0(const double* a, const double* b);

// pcl::eigen33's eigenvector of the smallest eigenvalue, with that eigenvalue (the smallest root
// of the characteristic cubic of the scaled matrix, PCL's coefficients and special cases) found
// by Newton's method instead of PCL's closed form (atan2, cos, sin): from 0, left of the smallest
// root, where the cubic is concave and increasing, the iterates rise monotonically to the root,
// quadratically once the two smallest roots are apart. The same root to rounding (PCL's closed
// form is the less accurate of the two), the same vector construction. Nearly equal smallest
// roots (slow convergence, an ill-conditioned vector) are left to pcl::eigen33 itself.
void smallestEigenvector(const Eigen::Matrix3d& mat, Eigen::Vector3d& eigenvector);

}  // namespace fast
}  // namespace stages
}  // namespace orchard_pcp
