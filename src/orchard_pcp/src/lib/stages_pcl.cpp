// The paper's stages with the PCL classes it used (sec. 6): VoxelGrid, StatisticalOutlierRemoval,
// MovingLeastSquares, SACSegmentation (RANSAC plane), EuclideanClusterExtraction.
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/common/common.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <pcl/surface/mls.h>

#include <algorithm>
#include <cmath>

#include "orchard_pcp/stages.h"

namespace orchard_pcp {
namespace stages {

bool validPoint(const Point& p) {
  // Finite, and not absurdly far: a coordinate beyond kMaxCoordinate is corrupt data, whose
  // squares and voxel indices would overflow.
  return std::fabs(p.x) <= kMaxCoordinate && std::fabs(p.y) <= kMaxCoordinate && std::fabs(p.z) <= kMaxCoordinate;
}

std::size_t removeNaN(const Cloud& in, Cloud& out, float range_max) {
  out.clear();
  out.reserve(in.size());
  const float r2 = range_max * range_max;
  std::size_t far = 0;
  for (const auto& p : in.points) {
    if (!validPoint(p)) continue;
    if (p.x * p.x + p.y * p.y + p.z * p.z <= r2)
      out.push_back(p);
    else
      ++far;
  }
  out.width = static_cast<std::uint32_t>(out.size());
  out.height = 1;
  out.is_dense = true;
  out.header = in.header;
  return far;
}

void cropRoi(const Cloud& in, const Roi& roi, Cloud& out) {
  out.clear();
  out.reserve(in.size());
  for (const auto& p : in.points)
    if (roi.contains(p)) out.push_back(p);
  out.width = static_cast<std::uint32_t>(out.size());
  out.height = 1;
  out.is_dense = true;
  out.header = in.header;
}

std::size_t removeNaNAndCrop(const Cloud& in, const Roi& roi, Cloud& out, float range_max) {
  // A NaN coordinate fails every plane test (comparisons with NaN are false), so one test does both.
  out.clear();
  out.reserve(in.size() / 8);
  if (roi.frustum) {
    // The hot loop of the fast order: every pixel of the frame passes here once. Only the kept
    // points are written (fresh memory costs page faults: 15 MB for a 1280x720 frame).
    const float tx = roi.tan_x, ty = roi.tan_y, ox = roi.off_x, oy = roi.off_y,
                z0 = std::max(roi.z_min, -kMaxCoordinate), z1 = std::min(roi.z_max, kMaxCoordinate);
    for (const auto& p : in.points)
      if (p.z >= z0 && p.z <= z1 && std::fabs(p.x) <= p.z * tx + ox && std::fabs(p.y) <= p.z * ty + oy)
        out.push_back(p);
  } else {
    for (const auto& p : in.points)
      if (roi.contains(p) && validPoint(p)) out.push_back(p);
  }
  // The range gate on the kept points only: the ROI leaves few, and it bounds the depth already.
  std::size_t far = 0;
  if (range_max < std::numeric_limits<float>::infinity()) {
    const float r2 = range_max * range_max;
    const std::size_t before = out.size();
    out.points.erase(std::remove_if(out.points.begin(), out.points.end(),
                                    [r2](const Point& p) { return p.x * p.x + p.y * p.y + p.z * p.z > r2; }),
                     out.points.end());
    far = before - out.size();
  }
  out.width = static_cast<std::uint32_t>(out.size());
  out.height = 1;
  out.is_dense = true;
  out.header = in.header;
  return far;
}

double voxelCells(const Cloud& in, double leaf) {
  if (in.empty()) return 0.0;
  Eigen::Vector4f lo, hi;
  pcl::getMinMax3D(in, lo, hi);
  const float inv = 1.0f / static_cast<float>(leaf);
  return (static_cast<double>((hi[0] - lo[0]) * inv) + 1) * (static_cast<double>((hi[1] - lo[1]) * inv) + 1) *
         (static_cast<double>((hi[2] - lo[2]) * inv) + 1);
}

void voxelPcl(const Cloud::ConstPtr& in, double leaf, Cloud& out) {
  // PCL refuses (with a warning on stderr) when its voxel indices would overflow and returns the
  // input: do the same without the warning (the pipeline checks voxelCells before it gets here).
  if (!in->empty() && !(voxelCells(*in, leaf) <= kMaxVoxelCells)) {
    out = *in;
    return;
  }
  pcl::VoxelGrid<Point> grid;
  grid.setInputCloud(in);
  const float l = static_cast<float>(leaf);
  grid.setLeafSize(l, l, l);
  grid.filter(out);
}

void outliersPcl(const Cloud::ConstPtr& in, int k, double stddev_mul, Cloud& out) {
  if (in->size() <= static_cast<std::size_t>(k)) {  // PCL needs k + 1 points: keep them all
    out = *in;
    return;
  }
  pcl::StatisticalOutlierRemoval<Point> sor;
  sor.setInputCloud(in);
  sor.setMeanK(k);
  sor.setStddevMulThresh(stddev_mul);
  sor.filter(out);
}

void mlsPcl(const Cloud::ConstPtr& in, double radius, int order, Cloud& out) {
  if (in->empty()) {
    out.clear();
    return;
  }
  pcl::MovingLeastSquares<Point, Point> mls;
  mls.setInputCloud(in);
  mls.setSearchMethod(pcl::search::KdTree<Point>::Ptr(new pcl::search::KdTree<Point>));
  mls.setSearchRadius(radius);
  mls.setPolynomialOrder(order);
  mls.setComputeNormals(false);
  mls.process(out);
}

bool groundPlane(const Cloud::ConstPtr& in, const GroundConfig& config, const Eigen::Vector3f& up,
                 Eigen::Vector4f& plane, std::vector<int>& inliers) {
  inliers.clear();
  if (in->size() < 3 || in->size() < static_cast<std::size_t>(config.min_inliers)) return false;
  pcl::SACSegmentation<Point> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(config.distance_threshold);
  seg.setMaxIterations(config.max_iterations);
  seg.setProbability(config.probability);
  seg.setInputCloud(in);
  pcl::PointIndices idx;
  pcl::ModelCoefficients coeff;
  seg.segment(idx, coeff);
  if (coeff.values.size() != 4 || idx.indices.size() < static_cast<std::size_t>(std::max(config.min_inliers, 3)))
    return false;
  plane = Eigen::Vector4f(coeff.values[0], coeff.values[1], coeff.values[2], coeff.values[3]);
  const float n = plane.head<3>().norm();
  if (!(n > 0.0f) || !std::isfinite(n)) return false;
  plane /= n;
  if (plane.head<3>().dot(up) < 0.0f) plane = -plane;
  inliers.assign(idx.indices.begin(), idx.indices.end());
  std::sort(inliers.begin(), inliers.end());
  return true;
}

void splitByIndices(const Cloud& in, const std::vector<int>& remove, Cloud& out, Cloud& removed) {
  out.clear();
  removed.clear();
  out.reserve(in.size() - std::min(in.size(), remove.size()));
  removed.reserve(remove.size());
  std::size_t r = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (r < remove.size() && static_cast<std::size_t>(remove[r]) == i) {
      removed.push_back(in[i]);
      ++r;
    } else {
      out.push_back(in[i]);
    }
  }
  out.width = static_cast<std::uint32_t>(out.size());
  out.height = 1;
  removed.width = static_cast<std::uint32_t>(removed.size());
  removed.height = 1;
  out.header = removed.header = in.header;
}

void clustersPcl(const Cloud::ConstPtr& in, double tolerance, bool sorted_search, Clusters& clusters) {
  clusters.clear();
  if (in->empty()) return;
  pcl::search::KdTree<Point>::Ptr tree(new pcl::search::KdTree<Point>(sorted_search));
  pcl::EuclideanClusterExtraction<Point> ec;
  ec.setClusterTolerance(tolerance);
  ec.setMinClusterSize(1);
  ec.setMaxClusterSize(std::numeric_limits<int>::max());
  ec.setSearchMethod(tree);
  ec.setInputCloud(in);
  std::vector<pcl::PointIndices> found;
  ec.extract(found);
  clusters.reserve(found.size());
  for (auto& f : found) clusters.emplace_back(f.indices.begin(), f.indices.end());
  canonicalOrder(clusters);
}

void canonicalOrder(Clusters& clusters) {
  for (auto& c : clusters) std::sort(c.begin(), c.end());
  std::sort(clusters.begin(), clusters.end(), [](const std::vector<int>& a, const std::vector<int>& b) {
    if (a.size() != b.size()) return a.size() > b.size();
    return a.front() < b.front();
  });
}

}  // namespace stages
}  // namespace orchard_pcp
