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

// The part of a triangle in front of the near plane, in pixel coordinates: a convex polygon of
// m (3 or 4) vertices, and the pixels of its bounding box within the image.
struct ScreenPolygon {
  int m = 0;
  double pu[4], pv[4];
  int c0 = 0, c1 = -1, r0 = 0, r1 = -1;
};

// False when nothing of the triangle (optical frame) lies in front of the near plane or over a pixel.
bool projectToScreen(const Camera& cam, const Vec3* v, ScreenPolygon& s) {
  Vec3 poly[4];
  s.m = clipNear(v, cam.near_z, poly);
  if (s.m < 3) return false;
  double u_lo = INFINITY, u_hi = -INFINITY, v_lo = INFINITY, v_hi = -INFINITY;
  for (int i = 0; i < s.m; ++i) {
    s.pu[i] = cam.fx * poly[i].x / poly[i].z + cam.cx;
    s.pv[i] = cam.fy * poly[i].y / poly[i].z + cam.cy;
    u_lo = std::min(u_lo, s.pu[i]);
    u_hi = std::max(u_hi, s.pu[i]);
    v_lo = std::min(v_lo, s.pv[i]);
    v_hi = std::max(v_hi, s.pv[i]);
  }
  s.c0 = std::max(0, static_cast<int>(std::ceil(u_lo)));
  s.c1 = std::min(cam.width - 1, static_cast<int>(std::floor(u_hi)));
  s.r0 = std::max(0, static_cast<int>(std::ceil(v_lo)));
  s.r1 = std::min(cam.height - 1, static_cast<int>(std::floor(v_hi)));
  return s.c0 <= s.c1 && s.r0 <= s.r1;
}

// The polygon's edges. Edge i: e(u, v) = eu * u + ev * v + e0 >= 0 inside (edges included:
// watertight). It bounds the row's columns at c = slope_i * r + offset_i: from below where
// eu_i > 0, from above where eu_i < 0; an edge with eu_i = 0 keeps or drops whole rows.
struct Edges {
  double eu[4], ev[4], e0[4], slope[4], offset[4];
};

// False for a polygon of no area (seen edge-on).
bool edgesOf(const ScreenPolygon& s, Edges& e) {
  const int m = s.m;
  double area = 0;
  for (int i = 0; i < m; ++i) {
    const int j = (i + 1) % m;
    area += s.pu[i] * s.pv[j] - s.pu[j] * s.pv[i];
  }
  if (area == 0.0) return false;
  const double sign = area > 0 ? 1.0 : -1.0;
  for (int i = 0; i < m; ++i) {
    const int j = (i + 1) % m;
    e.eu[i] = -sign * (s.pv[j] - s.pv[i]);
    e.ev[i] = sign * (s.pu[j] - s.pu[i]);
    e.e0[i] = -(e.eu[i] * s.pu[i] + e.ev[i] * s.pv[i]);
  }
  for (int i = 0; i < m; ++i) {
    e.slope[i] = e.eu[i] != 0.0 ? -e.ev[i] / e.eu[i] : 0.0;
    e.offset[i] = e.eu[i] != 0.0 ? -e.e0[i] / e.eu[i] : 0.0;
  }
  return true;
}

// Optical depth over the image of the plane n . p = d: along the ray r of pixel (col, row),
// z = d / (n . r), and n . r = den_u col + den_v row + den_0.
struct PlaneDepth {
  double den_u, den_v, den_0;
  float d;
};

// Writes depth and triangle t into z and tri (row stride W) at every pixel of the polygon where
// the plane is within [near, max] and nearer than what is there. True when any row had pixels.
inline bool drawRows(const ScreenPolygon& s, const Edges& e, const PlaneDepth& plane, float near_f, float max_f,
                     int W, int t, float* z, int32_t* tri) {
  const int m = s.m, c0 = s.c0, c1 = s.c1, r0 = s.r0, r1 = s.r1;
  const double den_u = plane.den_u, den_v = plane.den_v, den_0 = plane.den_0;
  const float d_f = plane.d, den_u_f = static_cast<float>(den_u);
  bool any = false;
  for (int r = r0; r <= r1; ++r) {
    // The row's span inside every edge (edges included, widened by a hair so that two
    // triangles sharing an edge leave no crack between them).
    double lo = c0, hi = c1;
    bool empty = false;
    for (int i = 0; i < m; ++i) {
      if (e.eu[i] > 0) {
        lo = std::max(lo, e.slope[i] * r + e.offset[i] - 1e-9);
      } else if (e.eu[i] < 0) {
        hi = std::min(hi, e.slope[i] * r + e.offset[i] + 1e-9);
      } else if (e.ev[i] * r + e.e0[i] < 0) {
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
  return any;
}

// The ray through pixel (col, row) is r = (a_u col + b_u, a_v row + b_v, 1): optical z = 1,
// so the hit's ray parameter is its optical depth, as in the ray caster.
struct PixelRays {
  double a_u, b_u, a_v, b_v;
};

// Draws triangle t (draw order) into z and tri; true when it covered any pixel row.
// Why always_inline: the triangle loop stays one function with the row loops in it (GCC would
// otherwise call this once per triangle).
[[gnu::always_inline]] inline bool drawTriangle(const Scene& scene, const Camera& cam, const PixelRays& rays, int t,
                                               float* z, int32_t* tri) {
  Vec3 v[3];
  for (int j = 0; j < 3; ++j) {
    double q[3];
    cam.toOptical(&scene.vertices[3 * scene.triangles[3 * t + j]], q);
    v[j] = {q[0], q[1], q[2]};
  }
  const double zmin = std::min({v[0].z, v[1].z, v[2].z});
  const double zmax = std::max({v[0].z, v[1].z, v[2].z});
  if (zmax < cam.near_z || zmin > cam.max_z) return false;
  // Depth from the triangle's plane n . p = d.
  const Vec3 n = cross(sub(v[1], v[0]), sub(v[2], v[0]));
  const double d = dot(n, v[0]);
  if (d == 0.0) return false;                  // the plane holds the eye: seen edge-on
  // The back of a closed surface is never the first hit from outside it (d > 0: the eye is
  // on the side the normal points away from).
  if (scene.tri_facing[t] * d > 0.0) return false;
  ScreenPolygon s;
  if (!projectToScreen(cam, v, s)) return false;
  Edges e;
  if (!edgesOf(s, e)) return false;
  const PlaneDepth plane{n.x * rays.a_u, n.y * rays.a_v, n.x * rays.b_u + n.y * rays.b_v + n.z, static_cast<float>(d)};
  return drawRows(s, e, plane, static_cast<float>(cam.near_z), static_cast<float>(cam.max_z), cam.width, t, z, tri);
}

}  // namespace

int renderVisibility(const Scene& scene, const Camera& cam, float* z, int32_t* tri) {
  const int W = cam.width, H = cam.height;
  std::fill(z, z + static_cast<size_t>(W) * H, std::numeric_limits<float>::infinity());
  std::fill(tri, tri + static_cast<size_t>(W) * H, -1);
  const PixelRays rays{1.0 / cam.fx, -cam.cx / cam.fx, 1.0 / cam.fy, -cam.cy / cam.fy};
  int drawn = 0;
  for (const Chunk& chunk : scene.chunks) {
    if (!cam.sees(chunk.lo, chunk.hi)) continue;
    for (int t = chunk.first; t < chunk.first + chunk.count; ++t) drawn += drawTriangle(scene, cam, rays, t, z, tri);
  }
  return drawn;
}

}  // namespace ORR_ISA
}  // namespace orchard_render
