#include "orchard_render/visibility.h"

#include "orchard_render/dispatch.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "orchard_render/isa_target.h"   // last: this file is built once per instruction set

namespace orchard_render {
namespace ORR_ISA {
namespace {

struct Vec3 {
  double x, y, z;
};

Vec3 sub(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

// Sutherland-Hodgman against z >= near: a triangle becomes a convex polygon of 0, 3 or 4 vertices.
int clipNear(const Vec3* in, double near_z, Vec3* out) {
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const Vec3& a = in[i];
    const Vec3& b = in[(i + 1) % 3];
    const bool a_in = a.z >= near_z, b_in = b.z >= near_z;
    if (a_in) out[n++] = a;
    if (a_in != b_in) {
      const double s = (near_z - a.z) / (b.z - a.z);
      out[n++] = {a.x + s * (b.x - a.x), a.y + s * (b.y - a.y), near_z};
    }
  }
  return n;
}

}  // namespace

int renderVisibility(const Scene& scene, const Camera& cam, float* z, int32_t* tri) {
  const int W = cam.width, H = cam.height;
  std::fill(z, z + static_cast<size_t>(W) * H, std::numeric_limits<float>::infinity());
  std::fill(tri, tri + static_cast<size_t>(W) * H, -1);
  // The ray through pixel (col, row) is r = (a_u col + b_u, a_v row + b_v, 1): optical z = 1,
  // so the hit's ray parameter is its optical depth, as in the ray caster.
  const double a_u = 1.0 / cam.fx, b_u = -cam.cx / cam.fx, a_v = 1.0 / cam.fy, b_v = -cam.cy / cam.fy;
  int drawn = 0;
  for (const Chunk& chunk : scene.chunks) {
    if (!cam.sees(chunk.lo, chunk.hi)) continue;
    for (int t = chunk.first; t < chunk.first + chunk.count; ++t) {
      Vec3 v[3];
      for (int j = 0; j < 3; ++j) {
        double q[3];
        cam.toOptical(&scene.vertices[3 * scene.triangles[3 * t + j]], q);
        v[j] = {q[0], q[1], q[2]};
      }
      const double zmin = std::min({v[0].z, v[1].z, v[2].z});
      const double zmax = std::max({v[0].z, v[1].z, v[2].z});
      if (zmax < cam.near_z || zmin > cam.max_z) continue;
      // Depth from the triangle's plane n . p = d: along ray r, z = d / (n . r).
      const Vec3 n = cross(sub(v[1], v[0]), sub(v[2], v[0]));
      const double d = dot(n, v[0]);
      if (d == 0.0) continue;                      // the plane holds the eye: seen edge-on
      // The back of a closed surface is never the first hit from outside it (d > 0: the eye is
      // on the side the normal points away from).
      if (scene.tri_facing[t] * d > 0.0) continue;
      Vec3 poly[4];
      const int m = clipNear(v, cam.near_z, poly);
      if (m < 3) continue;
      double pu[4], pv[4];
      double u_lo = INFINITY, u_hi = -INFINITY, v_lo = INFINITY, v_hi = -INFINITY;
      for (int i = 0; i < m; ++i) {
        pu[i] = cam.fx * poly[i].x / poly[i].z + cam.cx;
        pv[i] = cam.fy * poly[i].y / poly[i].z + cam.cy;
        u_lo = std::min(u_lo, pu[i]);
        u_hi = std::max(u_hi, pu[i]);
        v_lo = std::min(v_lo, pv[i]);
        v_hi = std::max(v_hi, pv[i]);
      }
      const int c0 = std::max(0, static_cast<int>(std::ceil(u_lo)));
      const int c1 = std::min(W - 1, static_cast<int>(std::floor(u_hi)));
      const int r0 = std::max(0, static_cast<int>(std::ceil(v_lo)));
      const int r1 = std::min(H - 1, static_cast<int>(std::floor(v_hi)));
      if (c0 > c1 || r0 > r1) continue;
      double area = 0;
      for (int i = 0; i < m; ++i) {
        const int j = (i + 1) % m;
        area += pu[i] * pv[j] - pu[j] * pv[i];
      }
      if (area == 0.0) continue;
      const double sign = area > 0 ? 1.0 : -1.0;
      // Edge i: e(u, v) = eu * u + ev * v + e0 >= 0 inside (edges included: watertight).
      double eu[4], ev[4], e0[4];
      for (int i = 0; i < m; ++i) {
        const int j = (i + 1) % m;
        eu[i] = -sign * (pv[j] - pv[i]);
        ev[i] = sign * (pu[j] - pu[i]);
        e0[i] = -(eu[i] * pu[i] + ev[i] * pv[i]);
      }
      const double den_u = n.x * a_u, den_v = n.y * a_v, den_0 = n.x * b_u + n.y * b_v + n.z;
      const float near_f = static_cast<float>(cam.near_z), max_f = static_cast<float>(cam.max_z);
      const float d_f = static_cast<float>(d), den_u_f = static_cast<float>(den_u);
      // Edge i bounds the row's columns at c = slope_i * r + offset_i: from below where eu_i > 0,
      // from above where eu_i < 0; an edge with eu_i = 0 keeps or drops whole rows.
      double slope[4], offset[4];
      for (int i = 0; i < m; ++i) {
        slope[i] = eu[i] != 0.0 ? -ev[i] / eu[i] : 0.0;
        offset[i] = eu[i] != 0.0 ? -e0[i] / eu[i] : 0.0;
      }
      bool any = false;
      for (int r = r0; r <= r1; ++r) {
        // The row's span inside every edge (edges included, widened by a hair so that two
        // triangles sharing an edge leave no crack between them).
        double lo = c0, hi = c1;
        bool empty = false;
        for (int i = 0; i < m; ++i) {
          if (eu[i] > 0) {
            lo = std::max(lo, slope[i] * r + offset[i] - 1e-9);
          } else if (eu[i] < 0) {
            hi = std::min(hi, slope[i] * r + offset[i] + 1e-9);
          } else if (ev[i] * r + e0[i] < 0) {
            empty = true;
          }
        }
        if (empty || lo > hi) continue;
        // ceil(lo) and floor(hi): both lie within [c0, c1] here, so truncation does it.
        int cl = static_cast<int>(lo);
        cl += cl < lo;
        const int cr_floor = static_cast<int>(hi);
        if (cl > cr_floor) continue;
        const int cr = cr_floor;
        const float den_l = static_cast<float>(den_u * cl + den_v * r + den_0);
        float* zrow = z + static_cast<size_t>(r) * W;
        int32_t* trow = tri + static_cast<size_t>(r) * W;
        // Branch-free so that the compiler vectorises it.
        for (int c = cl; c <= cr; ++c) {
          const float depth = d_f / (den_l + den_u_f * static_cast<float>(c - cl));
          const bool nearer = depth >= near_f && depth <= max_f && depth < zrow[c];
          zrow[c] = nearer ? depth : zrow[c];
          trow[c] = nearer ? t : trow[c];
        }
        any = true;
      }
      drawn += any;
    }
  }
  return drawn;
}

}  // namespace ORR_ISA
}  // namespace orchard_render
