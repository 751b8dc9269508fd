// Chains the stages in the configured order and times each; every cluster then goes through the
// checks and measurements of the paper's section 6 and beyond (cluster_analysis.h).
#include "orchard_pcp/pipeline.h"

#include "orchard_pcp/image_extent.h"
#include "orchard_pcp/stacked_merge.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <sstream>

#include "cluster_analysis.h"
#include "orchard_pcp/stages.h"

namespace orchard_pcp {
namespace {

double threadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

class Timer {
 public:
  Timer() : start_(std::chrono::steady_clock::now()), cpu_start_(threadCpuMs()) {}
  double ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  }
  double cpuMs() const { return threadCpuMs() - cpu_start_; }

 private:
  std::chrono::steady_clock::time_point start_;
  double cpu_start_;
};

}  // namespace

const char* statusName(ClusterStatus s) {
  switch (s) {
    case ClusterStatus::kAccepted:
      return "accepted";
    case ClusterStatus::kTooFewPoints:
      return "too_few_points";
    case ClusterStatus::kPartial:
      return "partial";
    case ClusterStatus::kTooShort:
      return "too_short";
    case ClusterStatus::kWiderThanTall:
      return "wider_than_tall";
  }
  return "?";
}

std::size_t Result::accepted() const {
  return static_cast<std::size_t>(std::count_if(clusters.begin(), clusters.end(), [](const TreeCluster& c) {
    return c.status == ClusterStatus::kAccepted;
  }));
}

bool Roi::containsPlanes(const Point& p) const {
  for (const auto& pl : planes)
    if (!(pl[0] * p.x + pl[1] * p.y + pl[2] * p.z + pl[3] >= 0.0f)) return false;
  return true;
}

float Roi::boundaryDistance(const Eigen::Vector3f& p) const {
  float d = std::numeric_limits<float>::max();
  for (const auto& pl : planes) d = std::min(d, pl.head<3>().dot(p) + pl[3]);
  return d;
}

Roi Roi::grown(float margin) const {
  Roi r = *this;
  for (auto& pl : r.planes) pl[3] += margin;
  if (frustum) {
    // Side plane (-cos a, 0, sin a, 0) moved out by m: x <= z tan a + m / cos a.
    r.off_x += margin * std::sqrt(1.0f + tan_x * tan_x);
    r.off_y += margin * std::sqrt(1.0f + tan_y * tan_y);
    r.z_min -= margin;
    r.z_max += margin;
  }
  return r;
}

Roi makeRoi(const RoiConfig& c) {
  Roi roi;
  if (c.shape == RoiShape::kFrustum) {
    const float ax = static_cast<float>(c.half_angle_x_deg * M_PI / 180.0);
    const float ay = static_cast<float>(c.half_angle_y_deg * M_PI / 180.0);
    // Inside: |x| <= z tan(ax), |y| <= z tan(ay), z_min <= z <= z_max; unit inward normals.
    roi.planes.emplace_back(-std::cos(ax), 0.0f, std::sin(ax), 0.0f);
    roi.planes.emplace_back(std::cos(ax), 0.0f, std::sin(ax), 0.0f);
    roi.planes.emplace_back(0.0f, -std::cos(ay), std::sin(ay), 0.0f);
    roi.planes.emplace_back(0.0f, std::cos(ay), std::sin(ay), 0.0f);
    roi.planes.emplace_back(0.0f, 0.0f, 1.0f, static_cast<float>(-c.z_min));
    roi.planes.emplace_back(0.0f, 0.0f, -1.0f, static_cast<float>(c.z_max));
    roi.frustum = true;
    roi.tan_x = std::tan(ax);
    roi.tan_y = std::tan(ay);
    roi.z_min = static_cast<float>(c.z_min);
    roi.z_max = static_cast<float>(c.z_max);
  } else {
    roi.planes.emplace_back(1.0f, 0.0f, 0.0f, static_cast<float>(-c.x_min));
    roi.planes.emplace_back(-1.0f, 0.0f, 0.0f, static_cast<float>(c.x_max));
    roi.planes.emplace_back(0.0f, 1.0f, 0.0f, static_cast<float>(-c.y_min));
    roi.planes.emplace_back(0.0f, -1.0f, 0.0f, static_cast<float>(c.y_max));
    roi.planes.emplace_back(0.0f, 0.0f, 1.0f, static_cast<float>(-c.box_z_min));
    roi.planes.emplace_back(0.0f, 0.0f, -1.0f, static_cast<float>(c.box_z_max));
  }
  return roi;
}

Eigen::Vector3f upFromPitch(double pitch_deg) {
  // Optical frame (x right, y down, z forward) of a camera pitched down by `pitch`: world up is
  // (0, -cos(pitch), -sin(pitch)).
  const double p = pitch_deg * M_PI / 180.0;
  return Eigen::Vector3f(0.0f, static_cast<float>(-std::cos(p)), static_cast<float>(-std::sin(p)));
}

Pipeline::Pipeline(const Config& config) : config_(config) { validate(config_); }

namespace {

// Writes each stage's timing into the result and, when asked for, a copy of its output cloud.
class StageLog {
 public:
  StageLog(Result& result, bool keep_clouds) : result_(result), keep_clouds_(keep_clouds) {}
  void time(const char* name, const Timer& t, std::size_t points) {
    result_.stages.push_back({name, t.ms(), t.cpuMs(), points});
  }
  void save(const char* name, const Cloud::Ptr& cloud) {
    if (keep_clouds_) result_.stage_clouds[name] = Cloud::ConstPtr(new Cloud(*cloud));
  }
  void warn(const std::string& line) { result_.warnings.push_back(line); }
  void keepRaw(const Cloud::Ptr& cloud) { result_.raw = cloud; }   // shared: never modified after

 private:
  Result& result_;
  bool keep_clouds_;
};

// The height axis: world up (from the frame, else from the configured pitch) or the camera's -y.
Eigen::Vector3f heightAxis(const HeightConfig& height, const FrameInfo& frame) {
  if (height.axis == HeightAxis::kGravity) return frame.has_up ? frame.up.normalized() : upFromPitch(height.pitch_deg);
  return Eigen::Vector3f(0.0f, -1.0f, 0.0f);
}

void voxelize(const Cloud::Ptr& in, const VoxelConfig& voxel, Cloud& out) {
  if (voxel.impl == Impl::kPcl)
    stages::voxelPcl(in, voxel.leaf_size, out);
  else
    stages::voxelGrid(*in, voxel.leaf_size, out);
}

void noteFar(std::size_t far, double range_max, StageLog& log) {
  if (far == 0) return;
  std::ostringstream s;
  s << far << " points farther than range_max " << range_max << " m dropped (saturated or far depth)";
  log.warn(s.str());
}

// false (and a warning) when the voxel grid over `cloud` would need more voxels than an int32
// index holds: pcl::VoxelGrid then passes every point through, and MLS runs for minutes.
bool voxelGridFits(const Cloud& cloud, double leaf, StageLog& log) {
  const double cells = stages::voxelCells(cloud, leaf);
  if (cells <= stages::kMaxVoxelCells) return true;
  std::ostringstream s;
  s << "frame not processed: a voxel grid of " << leaf << " m over its " << cloud.size()
    << " points would need " << cells << " voxels, more than its index holds (lower range_max)";
  log.warn(s.str());
  return false;
}

// The paper's order: NaN removal, voxel grid, ROI crop.
Cloud::Ptr cleanPaperOrder(const Config& c, const Roi& roi, const Cloud& input, StageLog& log) {
  Cloud::Ptr cur(new Cloud);
  {
    Timer t;
    noteFar(stages::removeNaN(input, *cur, static_cast<float>(c.range_max)), c.range_max, log);
    log.time("nan", t, cur->size());
  }
  log.keepRaw(cur);
  if (c.voxel.enabled && !voxelGridFits(*cur, c.voxel.leaf_size, log)) {
    cur->clear();
    return cur;
  }
  if (c.voxel.enabled) {
    Timer t;
    Cloud::Ptr next(new Cloud);
    voxelize(cur, c.voxel, *next);
    cur = next;
    log.time("voxel", t, cur->size());
    log.save("voxel", cur);
  }
  Timer t;
  Cloud::Ptr next(new Cloud);
  stages::cropRoi(*cur, roi, *next);
  cur = next;
  log.time("roi", t, cur->size());
  log.save("roi", cur);
  return cur;
}

// Crop first. With the voxel grid on, the first crop keeps a margin of two voxel diagonals
// and the exact crop follows the voxel grid: every voxel whose centroid lies in the ROI then
// has all its points, so the voxels and centroids are exactly those of the paper's order.
Cloud::Ptr cleanCropFirst(const Config& c, const Roi& roi, const Cloud& input, StageLog& log) {
  Cloud::Ptr cur(new Cloud);
  const float margin = c.voxel.enabled ? static_cast<float>(2.0 * std::sqrt(3.0) * c.voxel.leaf_size) + 1e-4f : 0.0f;
  {
    Timer t;
    noteFar(stages::removeNaNAndCrop(input, margin > 0.0f ? roi.grown(margin) : roi, *cur,
                                     static_cast<float>(c.range_max)),
            c.range_max, log);
    log.time("nan_roi", t, cur->size());
  }
  log.keepRaw(cur);
  if (c.voxel.enabled && !voxelGridFits(*cur, c.voxel.leaf_size, log)) {
    cur->clear();
    return cur;
  }
  if (c.voxel.enabled) {
    Timer t;
    Cloud::Ptr next(new Cloud), exact(new Cloud);
    voxelize(cur, c.voxel, *next);
    stages::cropRoi(*next, roi, *exact);
    cur = exact;
    log.time("voxel", t, cur->size());
    log.save("voxel", cur);
  }
  log.save("roi", cur);
  return cur;
}

// The stages below replace `cur` by their output (the input is freed within the stage's time).
void removeOutliers(const Config& c, Cloud::Ptr& cur, StageLog& log) {
  Timer t;
  Cloud::Ptr next(new Cloud);
  if (c.outliers.impl == Impl::kPcl)
    stages::outliersPcl(cur, c.outliers.mean_k, c.outliers.stddev_mul, *next);
  else
    stages::outliersGrid(*cur, c.outliers.mean_k, c.outliers.stddev_mul, *next,
                         c.voxel.enabled ? c.voxel.leaf_size : 0.0);
  cur = next;
  log.time("outliers", t, cur->size());
  log.save("outliers", cur);
}

void resample(const MlsConfig& mls, Cloud::Ptr& cur, StageLog& log) {
  Timer t;
  Cloud::Ptr next(new Cloud);
  if (mls.impl == Impl::kPcl)
    stages::mlsPcl(cur, mls.search_radius, mls.polynomial_order, *next);
  else
    stages::mlsGrid(*cur, mls.search_radius, mls.polynomial_order, *next);
  cur = next;
  log.time("mls", t, cur->size());
  log.save("mls", cur);
}

// Drops the objects less than `clearance` above the ground plane (on the side of `up`): what RANSAC's
// threshold leaves of uneven ground. Not added to res.ground, whose points are the plane's own.
std::size_t dropNearPlane(Result& res, double clearance) {
  Eigen::Vector3f n = res.ground_plane.head<3>();
  const float norm = n.norm();
  if (!(norm > 0.0f)) return 0;
  float d = res.ground_plane[3] / norm;
  n /= norm;
  if (n.dot(res.up) < 0.0f) {
    n = -n;
    d = -d;
  }
  const float c = static_cast<float>(clearance);
  Cloud kept;
  kept.points.reserve(res.objects->size());
  for (const auto& p : res.objects->points)
    if (n.dot(p.getVector3fMap()) + d >= c) kept.points.push_back(p);
  const std::size_t dropped = res.objects->size() - kept.size();
  kept.width = static_cast<std::uint32_t>(kept.size());
  kept.height = 1;
  kept.is_dense = res.objects->is_dense;
  kept.header = res.objects->header;
  res.objects->swap(kept);
  return dropped;
}

// Splits `cur` into res.objects and res.ground (all of it objects when no plane is found).
void removeGround(const GroundConfig& ground, const Cloud::Ptr& cur, Result& res, StageLog& log) {
  res.objects.reset(new Cloud);
  res.ground.reset(new Cloud);
  Timer t;
  std::vector<int> inliers;
  if (ground.enabled)
    res.ground_found = ground.impl == Impl::kPcl
                           ? stages::groundPlane(cur, ground, res.up, res.ground_plane, inliers)
                           : stages::groundPlaneFast(cur, ground, res.up, res.ground_plane, inliers);
  if (res.ground_found) {
    const double tilt =
        std::acos(std::min(1.0f, std::fabs(res.ground_plane.head<3>().normalized().dot(res.up)))) * 180.0 / M_PI;
    if (tilt > ground.max_tilt_deg) {
      std::ostringstream w;
      w << "the largest plane (" << inliers.size() << " points) is tilted " << static_cast<int>(std::lround(tilt))
        << " deg from up (ground/max_tilt_deg " << ground.max_tilt_deg
        << "): no ground in view, nothing removed";
      log.warn(w.str());
      res.ground_found = false;
      inliers.clear();
    }
  }
  if (res.ground_found) {
    stages::splitByIndices(*cur, inliers, *res.objects, *res.ground);
    res.ground_inliers = inliers.size();
    if (ground.clearance > 0.0) res.ground_clearance_removed = dropNearPlane(res, ground.clearance);
  } else {
    *res.objects = *cur;
  }
  log.time("ground", t, res.objects->size());
}

stages::Clusters extractClusters(const Config& c, const Result& res, StageLog& log) {
  stages::Clusters clusters;
  Timer t;
  if (c.cluster.search == ClusterSearch::kGrid)
    stages::clustersGrid(*res.objects, c.cluster.tolerance, clusters);
  else
    stages::clustersPcl(res.objects, c.cluster.tolerance, c.cluster.search == ClusterSearch::kKdTreeSorted,
                        clusters);
  if (c.cluster.merge_stacked)
    mergeStackedClusters(*res.objects, res.up, c.cluster.merge_gap, c.checks.min_points / 5, clusters);
  log.time("clustering", t, clusters.size());
  return clusters;
}

// Moves the clusters into res.clusters, measured and checked.
void analyseClusters(const Config& c, const Roi& roi, stages::Clusters& clusters, Result& res, StageLog& log) {
  Timer t;
  res.clusters.resize(clusters.size());
  for (std::size_t i = 0; i < clusters.size(); ++i) {
    TreeCluster& tc = res.clusters[i];
    tc.id = static_cast<int>(i);
    tc.indices = std::move(clusters[i]);
    analyseCluster(c, roi, *res.objects, res, tc);
  }
  log.time("checks", t, res.accepted());
}

}  // namespace

Result Pipeline::process(const Cloud& input, const FrameInfo& frame, bool keep) const {
  const Config& c = config_;
  Result res;
  res.input_points = input.size();
  // The frustum no wider than the image: a tree cut by the image edge is then partial.
  const Roi roi = makeRoi(fitRoiToImage(c.roi, imageExtent(input)));
  res.up = heightAxis(c.height, frame);
  const Timer total;
  StageLog log(res, keep);

  Cloud::Ptr cur = c.order == Order::kPaper ? cleanPaperOrder(c, roi, input, log) : cleanCropFirst(c, roi, input, log);
  if (c.outliers.enabled) removeOutliers(c, cur, log);
  if (c.mls.enabled) resample(c.mls, cur, log);
  removeGround(c.ground, cur, res, log);
  stages::Clusters clusters = extractClusters(c, res, log);
  analyseClusters(c, roi, clusters, res, log);
  res.total_ms = total.ms();
  res.total_cpu_ms = total.cpuMs();
  return res;
}

}  // namespace orchard_pcp
