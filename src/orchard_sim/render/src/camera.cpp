#include "orchard_render/camera.h"

namespace orchard_render {

void Camera::toOptical(const float* p, double* q) const {
  const double d[3] = {p[0] - t[0], p[1] - t[1], p[2] - t[2]};
  // optical = R^T (p - t)
  for (int i = 0; i < 3; ++i) q[i] = R[i] * d[0] + R[3 + i] * d[1] + R[6 + i] * d[2];
}

bool Camera::sees(const float* lo, const float* hi) const {
  // The box is outside when all 8 corners lie behind one of the frustum's 6 planes.
  double planes[6][8];
  for (int c = 0; c < 8; ++c) {
    const float p[3] = {(c & 1) ? hi[0] : lo[0], (c & 2) ? hi[1] : lo[1], (c & 4) ? hi[2] : lo[2]};
    double q[3];
    toOptical(p, q);
    planes[0][c] = q[2] - near_z;
    planes[1][c] = max_z - q[2];
    planes[2][c] = fx * q[0] + (cx + 0.5) * q[2];                  // u >= -0.5
    planes[3][c] = (width - 0.5 - cx) * q[2] - fx * q[0];          // u <= W - 0.5
    planes[4][c] = fy * q[1] + (cy + 0.5) * q[2];
    planes[5][c] = (height - 0.5 - cy) * q[2] - fy * q[1];
  }
  for (auto& plane : planes) {
    bool all_out = true;
    for (double d : plane) all_out = all_out && d < 0;
    if (all_out) return false;
  }
  return true;
}

}  // namespace orchard_render
