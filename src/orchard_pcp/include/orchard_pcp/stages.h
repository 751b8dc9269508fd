// The stages of the pipeline as free functions, each with the PCL implementation the paper used
// (stages_pcl.cpp) and, where the project has one, a faster grid implementation
// (src/lib/fast/). Pipeline (pipeline.h) chains them; tests call them one by one.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <vector>

#include "orchard_pcp/config.h"
#include "orchard_pcp/pipeline.h"

namespace orchard_pcp {
namespace stages {

using Clusters = std::vector<std::vector<int>>;

// The horizontal axis across the view for the vertical `up` (unit): the camera's x without its
// vertical part (its z for a camera looking straight down), normalised. Widths are measured on it.
inline Eigen::Vector3f acrossAxis(const Eigen::Vector3f& up) {
  Eigen::Vector3f across = Eigen::Vector3f::UnitX() - up * up.x();
  if (across.norm() < 1e-3f) across = Eigen::Vector3f::UnitZ() - up * up.z();
  return across.normalized();
}

// --- NaN removal and ROI (sec. 6) ---------------------------------------------------------
// Largest |coordinate| of a valid point (m): anything farther is corrupt data.
constexpr float kMaxCoordinate = 1.0e4f;
// Finite and within kMaxCoordinate.
bool validPoint(const Point& p);
// Points with a non-finite (or beyond kMaxCoordinate) coordinate, or farther than range_max (m)
// from the sensor, dropped; unorganized output. Returns how many were dropped for the range.
std::size_t removeNaN(const Cloud& in, Cloud& out, float range_max = std::numeric_limits<float>::infinity());
// Points inside the ROI.
void cropRoi(const Cloud& in, const Roi& roi, Cloud& out);
// Both in one pass (the fast order): finite, within range_max and inside the ROI. Returns how
// many valid points were dropped for the range alone.
std::size_t removeNaNAndCrop(const Cloud& in, const Roi& roi, Cloud& out,
                             float range_max = std::numeric_limits<float>::infinity());

// --- voxel grid (sec. 6) -------------------------------------------------------------------
// Voxels of edge `leaf` the bounding box of `in` spans, as pcl::VoxelGrid counts them for its
// int32 index (it passes a cloud through unreduced above kMaxVoxelCells).
double voxelCells(const Cloud& in, double leaf);
constexpr double kMaxVoxelCells = 2147483647.0;
// pcl::VoxelGrid: centroid of the points of each voxel, voxels aligned to multiples of leaf.
void voxelPcl(const Cloud::ConstPtr& in, double leaf, Cloud& out);
// Same voxels (same float arithmetic as PCL), keys radix-sorted, centroids in the same order.
void voxelGrid(const Cloud& in, double leaf, Cloud& out);

// --- statistical outlier removal (sec. 6) --------------------------------------------------
// pcl::StatisticalOutlierRemoval with a k-d tree: mean distance to the k nearest neighbours,
// removed when above (mean + mul * std) of all those mean distances.
void outliersPcl(const Cloud::ConstPtr& in, int k, double stddev_mul, Cloud& out);
// The same statistic with exact k nearest neighbours found in a voxel hash. spacing: the
// typical point spacing (the voxel leaf), a hint for the hash's cell size (0: estimated).
void outliersGrid(const Cloud& in, int k, double stddev_mul, Cloud& out, double spacing = 0.0);
// Mean distance to the k nearest neighbours of every point (exact), as both use it.
void meanKnnDistances(const Cloud& in, int k, std::vector<float>& mean_distance, double spacing = 0.0);

// --- moving least squares (sec. 6) ---------------------------------------------------------
void mlsPcl(const Cloud::ConstPtr& in, double radius, int order, Cloud& out);
// pcl::MovingLeastSquares' computation (order 0 and 1: the query projected on the plane of its
// neighbours' centroid and covariance; order 2: plus the Gaussian-weighted quadratic fit,
// SIMPLE projection; points with fewer than 3 neighbours dropped), neighbours within the radius
// found in a voxel hash instead of a k-d tree, vectorized. Orders 0..2.
void mlsGrid(const Cloud& in, double radius, int order, Cloud& out);

// --- RANSAC ground plane (sec. 6) ----------------------------------------------------------
// Largest plane; returns false when none with >= min_inliers. plane: unit normal, oriented so
// that normal . up > 0.
bool groundPlane(const Cloud::ConstPtr& in, const GroundConfig& config, const Eigen::Vector3f& up,
                 Eigen::Vector4f& plane, std::vector<int>& inliers);
// The same RANSAC: PCL's plane model draws the samples with its seeded generator and computes
// the hypotheses (the same ones, in the same order), PCL's refinement; only the inlier count of
// each hypothesis is this package's (vectorized), so the same plane and inliers come out.
bool groundPlaneFast(const Cloud::ConstPtr& in, const GroundConfig& config, const Eigen::Vector3f& up,
                     Eigen::Vector4f& plane, std::vector<int>& inliers);
// in minus the points at `remove` (sorted ascending) -> out; the removed ones -> removed.
void splitByIndices(const Cloud& in, const std::vector<int>& remove, Cloud& out, Cloud& removed);

// --- Euclidean clustering (sec. 6) ---------------------------------------------------------
// pcl::EuclideanClusterExtraction with a k-d tree (sorted: PCL's default). Clusters of every size
// (min 1), largest first.
void clustersPcl(const Cloud::ConstPtr& in, double tolerance, bool sorted_search, Clusters& clusters);
// Connected components of the tolerance graph by union-find over a grid of cell = tolerance:
// exactly the same clusters as PCL's, largest first (ties: lowest first index first).
void clustersGrid(const Cloud& in, double tolerance, Clusters& clusters);

// Sorts clusters largest first, ties by their smallest index, each cluster ascending.
void canonicalOrder(Clusters& clusters);

}  // namespace stages
}  // namespace orchard_pcp
