// Small synthetic scenes with a known answer, in a camera optical frame (x right, y down,
// z forward): a ground plane, vertical cylinders ("trees"), boxes, blobs; seeded noise.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "orchard_pcp/pipeline.h"

namespace orchard_pcp {
namespace test {

struct Scene {
  Cloud cloud;
  std::mt19937 rng{42};
  float noise = 0.003f;   // m, Gaussian on every coordinate
  // Camera pitch (+ = looking down): points are given in the world-aligned frame below, then
  // rotated into the pitched optical frame.
  double pitch_deg = 0.0;

  void add(float x, float y, float z) {
    std::normal_distribution<float> n(0.0f, noise);
    Eigen::Vector3f p(x + n(rng), y + n(rng), z + n(rng));
    const float a = static_cast<float>(pitch_deg * M_PI / 180.0);
    // Level optical frame -> optical frame of a camera pitched down by a (rotation about x).
    const Eigen::Vector3f q(p.x(), std::cos(a) * p.y() - std::sin(a) * p.z(), std::sin(a) * p.y() + std::cos(a) * p.z());
    cloud.push_back(Point(q.x(), q.y(), q.z()));
  }
  // Ground at optical y = camera_height (level camera), x in [x0, x1], z in [z0, z1].
  void ground(float camera_height, float x0, float x1, float z0, float z1, float step) {
    for (float z = z0; z <= z1; z += step)
      for (float x = x0; x <= x1; x += step) add(x, camera_height, z);
  }
  // Vertical cylinder standing on the ground, the half facing the camera.
  void cylinder(float camera_height, float cx, float cz, float radius, float height, float step) {
    const int around = std::max(6, static_cast<int>(M_PI * radius / step));
    for (float h = 0.0f; h <= height; h += step)
      for (int k = 0; k <= around; ++k) {
        const float a = static_cast<float>(M_PI * k / around);  // front half: 0..pi
        add(cx + radius * std::cos(a), camera_height - h, cz - radius * std::sin(a));
      }
  }
  // Upright rectangle facing the camera (a wall / hedge), width x height, at depth z.
  void wall(float camera_height, float x0, float x1, float z, float height, float step) {
    for (float h = 0.0f; h <= height; h += step)
      for (float x = x0; x <= x1; x += step) add(x, camera_height - h, z);
  }
  // Blob of n points around (x, y, z).
  void blob(float x, float y, float z, float radius, int n) {
    std::uniform_real_distribution<float> u(-radius, radius);
    for (int i = 0; i < n; ++i) add(x + u(rng), y + u(rng), z + u(rng));
  }
  void finish() {
    cloud.width = static_cast<std::uint32_t>(cloud.size());
    cloud.height = 1;
    cloud.is_dense = true;
  }
};

// A depth camera's pixels (level, pinhole, f px, w x h, `camera_height` above the ground) on a
// vertical cylinder ("stem", `tall` m) at (cx, cz), the ground, and a far wall at z = wall_z:
// every point on its pixel's ray, depth noise sigma = noise_coeff * z^2 along the ray. Flying
// pixels: each background pixel beside the stem (its footprint straddles the edge) takes a depth
// mixed between the two (uniform), as a real D435i's edges do.
inline Cloud rayCastStem(float camera_height, float cx, float cz, float radius, float tall, float wall_z,
                         bool flying, float noise_coeff = 0.005f, int w = 640, int h = 480, float f = 385.0f,
                         unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n01(0.0f, 1.0f);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  std::vector<float> depth(static_cast<std::size_t>(w) * h), stem(depth.size(), 0.0f);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float dx = (u + 0.5f - 0.5f * w) / f, dy = (v + 0.5f - 0.5f * h) / f;   // ray (dx, dy, 1)
      float z = wall_z;
      if (dy > 0.0f) z = std::min(z, camera_height / dy);                            // ground y = height
      // Cylinder x^2 + z^2 = r^2 around (cx, cz): (z dx - cx)^2 + (z - cz)^2 = r^2.
      const float A = dx * dx + 1.0f, B = -2.0f * (dx * cx + cz), C = cx * cx + cz * cz - radius * radius;
      const float disc = B * B - 4.0f * A * C;
      if (disc >= 0.0f) {
        const float zc = (-B - std::sqrt(disc)) / (2.0f * A);
        if (zc > 0.0f && zc < z && camera_height - zc * dy <= tall) {
          z = zc;
          stem[static_cast<std::size_t>(v) * w + u] = 1.0f;
        }
      }
      depth[static_cast<std::size_t>(v) * w + u] = z;
    }
  Cloud cloud;
  for (int v = 1; v + 1 < h; ++v)
    for (int u = 1; u + 1 < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      float z = depth[i];
      const float near_stem = stem[i - 1] + stem[i + 1] + stem[i - w] + stem[i + w] + stem[i];
      if (flying && stem[i] == 0.0f && near_stem > 0.0f) {   // just outside the silhouette: a mixed depth
        float zs = z, zb = z;
        for (std::size_t j : {i - 1, i + 1, i - w, i + w, i}) {
          if (stem[j] > 0.0f) zs = std::min(zs, depth[j]);
          else zb = std::max(zb, depth[j]);
        }
        z = zs + u01(rng) * (zb - zs);
      }
      z += noise_coeff * z * z * n01(rng);
      const float dx = (u + 0.5f - 0.5f * w) / f, dy = (v + 0.5f - 0.5f * h) / f;
      cloud.push_back(Point(dx * z, dy * z, z));
    }
  cloud.width = static_cast<std::uint32_t>(cloud.size());
  cloud.height = 1;
  cloud.is_dense = true;
  return cloud;
}

inline Cloud randomCloud(std::mt19937& rng, int n, float extent) {
  std::uniform_real_distribution<float> u(-extent, extent);
  Cloud c;
  for (int i = 0; i < n; ++i) c.push_back(Point(u(rng), u(rng), u(rng) + 2.0f * extent));
  c.width = static_cast<std::uint32_t>(c.size());
  c.height = 1;
  return c;
}

// Clustered random cloud: blobs of various density, plus uniform noise.
inline Cloud blobCloud(std::mt19937& rng, int blobs, int per_blob, int noise_points) {
  std::uniform_real_distribution<float> c(-1.0f, 1.0f), r(0.02f, 0.3f);
  std::normal_distribution<float> g(0.0f, 1.0f);
  Cloud out;
  for (int b = 0; b < blobs; ++b) {
    const float cx = c(rng), cy = c(rng), cz = c(rng) + 3.0f, s = r(rng);
    for (int i = 0; i < per_blob; ++i) out.push_back(Point(cx + s * g(rng), cy + s * g(rng), cz + s * g(rng)));
  }
  for (int i = 0; i < noise_points; ++i) out.push_back(Point(c(rng), c(rng), c(rng) + 3.0f));
  out.width = static_cast<std::uint32_t>(out.size());
  out.height = 1;
  return out;
}

}  // namespace test
}  // namespace orchard_pcp
