#include "orchard_render/scene.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace orchard_render {
namespace {

int findRoot(std::vector<int>& parent, int v) {
  while (parent[v] != v) v = parent[v] = parent[parent[v]];
  return v;
}

// Facing sign per triangle (Scene::tri_facing): surfaces are the vertex-connected components;
// one is closed when every directed edge a->b has its reverse b->a in another triangle, and its
// signed volume tells outward (+) from inward (-) winding.
std::vector<int8_t> closedSurfaceFacing(const std::vector<float>& v, const std::vector<int32_t>& tris) {
  const int n_t = static_cast<int>(tris.size() / 3);
  const int n_v = static_cast<int>(v.size() / 3);
  std::vector<uint64_t> edges;
  edges.reserve(3 * static_cast<size_t>(n_t));
  auto edge = [](uint32_t a, uint32_t b) { return (static_cast<uint64_t>(a) << 32) | b; };
  for (int t = 0; t < n_t; ++t)
    for (int j = 0; j < 3; ++j) edges.push_back(edge(tris[3 * t + j], tris[3 * t + (j + 1) % 3]));
  std::sort(edges.begin(), edges.end());
  auto has = [&](uint64_t e) { return std::binary_search(edges.begin(), edges.end(), e); };
  std::vector<int> parent(n_v);
  std::iota(parent.begin(), parent.end(), 0);
  for (int t = 0; t < n_t; ++t)
    for (int j = 1; j < 3; ++j) parent[findRoot(parent, tris[3 * t + j])] = findRoot(parent, tris[3 * t]);
  std::vector<char> open(n_v, 0);
  std::vector<double> volume(n_v, 0.0);
  for (int t = 0; t < n_t; ++t) {
    const int root = findRoot(parent, tris[3 * t]);
    for (int j = 0; j < 3; ++j)
      if (!has(edge(tris[3 * t + (j + 1) % 3], tris[3 * t + j]))) open[root] = 1;
    const float* a = &v[3 * tris[3 * t]];
    const float* b = &v[3 * tris[3 * t + 1]];
    const float* c = &v[3 * tris[3 * t + 2]];
    volume[root] += a[0] * (static_cast<double>(b[1]) * c[2] - static_cast<double>(b[2]) * c[1]) +
                    a[1] * (static_cast<double>(b[2]) * c[0] - static_cast<double>(b[0]) * c[2]) +
                    a[2] * (static_cast<double>(b[0]) * c[1] - static_cast<double>(b[1]) * c[0]);
  }
  std::vector<int8_t> facing(n_t, 0);
  for (int t = 0; t < n_t; ++t) {
    const int root = findRoot(parent, tris[3 * t]);
    if (!open[root] && volume[root] != 0.0) facing[t] = volume[root] > 0 ? 1 : -1;
  }
  return facing;
}

}  // namespace

Scene::Scene(const float* v, int n_vertices, const int32_t* tris, int n_triangles, const float* attributes,
             const int32_t* owners, float chunk_size)
    : vertices(v, v + 3 * static_cast<size_t>(n_vertices)) {
  if (n_triangles <= 0) throw std::invalid_argument("the mesh has no triangles");
  if (!(chunk_size > 0)) throw std::invalid_argument("chunk size must be positive");
  for (int i = 0; i < 3 * n_triangles; ++i)
    if (tris[i] < 0 || tris[i] >= n_vertices) throw std::invalid_argument("triangle vertex index out of range");
  // Chunk of each triangle: the ground-plane cell of its centroid.
  std::vector<double> cxy(2 * static_cast<size_t>(n_triangles));
  double lo[2] = {INFINITY, INFINITY};
  for (int t = 0; t < n_triangles; ++t) {
    for (int k = 0; k < 2; ++k) {
      double c = 0;
      for (int j = 0; j < 3; ++j) c += v[3 * tris[3 * t + j] + k];
      cxy[2 * t + k] = c / 3.0;
      lo[k] = std::min(lo[k], c / 3.0);
    }
  }
  std::vector<int64_t> key(n_triangles);
  int64_t rows = 1;
  for (int t = 0; t < n_triangles; ++t)
    rows = std::max<int64_t>(rows, static_cast<int64_t>((cxy[2 * t + 1] - lo[1]) / chunk_size) + 1);
  for (int t = 0; t < n_triangles; ++t)
    key[t] = static_cast<int64_t>((cxy[2 * t] - lo[0]) / chunk_size) * rows +
             static_cast<int64_t>((cxy[2 * t + 1] - lo[1]) / chunk_size);
  tri_id.resize(n_triangles);
  std::iota(tri_id.begin(), tri_id.end(), 0);
  std::stable_sort(tri_id.begin(), tri_id.end(), [&](int a, int b) { return key[a] < key[b]; });

  triangles.resize(3 * static_cast<size_t>(n_triangles));
  tri_owner.resize(n_triangles);
  tri_attr.resize(static_cast<size_t>(kNumAttr) * n_triangles);
  for (int i = 0; i < n_triangles; ++i) {
    const int t = tri_id[i];
    for (int j = 0; j < 3; ++j) triangles[3 * i + j] = tris[3 * t + j];
    tri_owner[i] = owners[t];
    std::copy(attributes + static_cast<size_t>(kNumAttr) * t, attributes + static_cast<size_t>(kNumAttr) * (t + 1),
              tri_attr.begin() + static_cast<size_t>(kNumAttr) * i);
  }
  tri_facing = closedSurfaceFacing(vertices, triangles);
  for (int i = 0; i < n_triangles; ++i) {
    if (i == 0 || key[tri_id[i]] != key[tri_id[i - 1]]) {
      Chunk c;
      c.first = i;
      std::fill(c.lo, c.lo + 3, INFINITY);
      std::fill(c.hi, c.hi + 3, -INFINITY);
      chunks.push_back(c);
    }
    Chunk& c = chunks.back();
    ++c.count;
    for (int j = 0; j < 3; ++j) {
      const float* p = &vertices[3 * triangles[3 * i + j]];
      for (int k = 0; k < 3; ++k) {
        c.lo[k] = std::min(c.lo[k], p[k]);
        c.hi[k] = std::max(c.hi[k], p[k]);
      }
    }
  }
}

}  // namespace orchard_render
