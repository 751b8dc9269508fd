// The static orchard mesh as the rasteriser needs it: triangles sorted into ground-plane
// chunks (for view-frustum culling), per-triangle shading attributes and owners.
#pragma once

#include <cstdint>
#include <vector>

namespace orchard_render {

// Per-triangle shading attributes, the rows of orchard_sim.shading.Shader.tri_attr.
enum Attr {
  kNormal = 0, kAlbedo = 3, kInvCell = 6, kCellAmp = 7, kPatchFreq = 8, kPatchAmp = 9,
  kTint = 10, kTranslucency = 13, kStripeFreq = 14, kStripeAmp = 15, kNumAttr = 16
};

struct Chunk {
  int first = 0;           // first triangle (in draw order)
  int count = 0;
  float lo[3] = {0, 0, 0};  // bounding box of its triangles, map frame
  float hi[3] = {0, 0, 0};
};

struct Scene {
  std::vector<float> vertices;      // (V, 3) map frame
  std::vector<int32_t> triangles;   // (T, 3) in draw order (sorted by chunk)
  std::vector<int32_t> tri_id;      // (T,) the caller's triangle index of each drawn triangle
  std::vector<int32_t> tri_owner;   // (T,) owner, draw order
  std::vector<float> tri_attr;      // (T, kNumAttr) draw order
  // +1 / -1: the triangle is part of a closed, consistently wound surface with outward normals
  // (v1 - v0) x (v2 - v0) / inward ones, so from outside only its front can be the first hit and
  // its back is skipped; 0: an open surface (the ground, a wall, a tube's open end), drawn both sides.
  std::vector<int8_t> tri_facing;
  std::vector<Chunk> chunks;

  // triangles (T, 3), attributes (T, kNumAttr) and owners (T,) in the caller's order.
  Scene(const float* vertices, int n_vertices, const int32_t* triangles, int n_triangles,
        const float* attributes, const int32_t* owners, float chunk_size);
  int numTriangles() const { return static_cast<int>(tri_id.size()); }
};

}  // namespace orchard_render
