// A pinhole camera pose and its view frustum, in the conventions of orchard_sim.camera_model:
// optical frame z forward, x right, y down; pixel (col, row) centred at (u, v) = (col, row).
#pragma once

#include "orchard_render/scene.h"

namespace orchard_render {

struct Camera {
  int width = 0, height = 0;
  double fx = 1, fy = 1, cx = 0, cy = 0;
  double R[9];       // R_map_optical, row-major: map = R * optical + t
  double t[3];
  double near_z = 1e-3;   // m: closer hits are not seen
  double max_z = 1e30;    // m: optical depth beyond which nothing is seen (the ray caster's t_max)

  // optical frame coordinates of a map point
  void toOptical(const float* p, double* q) const;
  // does the box [lo, hi] (map) meet the view frustum within [near_z, max_z]?
  bool sees(const float* lo, const float* hi) const;
};

}  // namespace orchard_render
