// The D435i depth stream after the scan converter: the stereo error model (the C++ twin of
// orchard_sim/depth_noise.py: noise growing with z^2, random and edge dropouts, depth range)
// and the organized point cloud textured from the colour image, as realsense-ros publishes it.
#pragma once

#include <cstdint>

namespace orchard_render {

struct DepthNoise {
  float rms_coeff;          // sigma = rms_coeff * z^2 (m)
  float dropout_prob;       // random invalid pixels
  float edge_threshold;     // m: depth step to a 4-neighbour that marks a discontinuity
  float edge_dropout_prob;  // invalid pixels on discontinuities
  float reach;              // m: true depths beyond it can never come back valid
  float depth_min, depth_max;
};

// Per-pixel random numbers, counter-based: stream s of pixel i under a frame's seed. The same
// function written with NumPy (depth_noise._pixel_hash) gives the same bits.
inline uint32_t pixelHash(uint32_t i, uint32_t seed, uint32_t stream) {
  uint32_t h = i * 0x9E3779B1u ^ stream * 0x85EBCA6Bu;
  h ^= h >> 16;
  h *= 0x7FEB352Du;
  h ^= h >> 15;
  h ^= seed;
  h *= 0x846CA68Bu;
  h ^= h >> 16;
  return h;
}

// out (h*w) noisy depth (m, 0 = invalid) from the true depth z (inf or <= 0 on a miss);
// gauss: 65536 standard-normal quantiles, indexed by 16 bits of a pixel hash. Blob holes are
// drawn by the caller (a few ellipses per frame).
void applyDepthNoise(const float* z, int w, int h, const DepthNoise& cfg, uint32_t seed, const float* gauss,
                     float* out);

// cloud (h*w*3) in the depth optical frame (NaN where depth is 0), and the colour of each point
// looked up in the colour image (black outside it): R, t map depth-optical points into the
// colour optical frame; K* = fx, fy, cx, cy. packed (h*w*4, may be NULL): the same points in
// PointCloud2's x y z rgb layout.
void depthToColouredCloud(const float* depth, int w, int h, const double* K_depth, const double* R, const double* t,
                          const double* K_colour, int colour_w, int colour_h, const uint8_t* colour, float* cloud,
                          uint8_t* cloud_rgb, float* packed);

}  // namespace orchard_render
