// Chains the stages in the configured order, times each, and runs the cluster checks and
// measurements of the paper's section 6 (and the options beyond it).
#include "orchard_pcp/pipeline.h"
#include "orchard_pcp/stacked_merge.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>

#include "orchard_pcp/stages.h"

namespace orchard_pcp {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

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

double median(std::vector<float>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  double hi = v[m];
  if (v.size() % 2 == 1) return hi;
  double lo = *std::max_element(v.begin(), v.begin() + m);
  return 0.5 * (lo + hi);
}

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

// Measures one cluster and runs the checks of sec. 6 in the paper's order.
void analyse(const Config& cfg, const Roi& roi, const Cloud& objects, const Result& res, TreeCluster& tc) {
  const Eigen::Vector3f u = res.up;
  const Eigen::Vector3f across = stages::acrossAxis(u);

  tc.point_count = tc.indices.size();
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  float h_lo = std::numeric_limits<float>::max(), h_hi = std::numeric_limits<float>::lowest();
  float a_lo = h_lo, a_hi = h_hi;
  float boundary = std::numeric_limits<float>::max();
  for (int i : tc.indices) {
    const Eigen::Vector3f p = objects[i].getVector3fMap();
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    sum += p.cast<double>();
    const float h = p.dot(u), a = p.dot(across);
    h_lo = std::min(h_lo, h);
    h_hi = std::max(h_hi, h);
    a_lo = std::min(a_lo, a);
    a_hi = std::max(a_hi, a);
    boundary = std::min(boundary, roi.boundaryDistance(p));
  }
  tc.min = lo;
  tc.max = hi;
  tc.centroid = (sum / static_cast<double>(std::max<std::size_t>(1, tc.point_count))).cast<float>();
  tc.extent = h_hi - h_lo;
  tc.width = a_hi - a_lo;
  tc.min_boundary_distance = boundary;
  tc.height = tc.extent + cfg.height.offset;
  tc.trunk_diameter = kNaN;
  tc.crown_width = kNaN;
  tc.ground_level = kNaN;

  // Checks, in the paper's order (sec. 6).
  if (tc.point_count < static_cast<std::size_t>(cfg.checks.min_points)) {
    tc.status = ClusterStatus::kTooFewPoints;
  } else if (boundary < cfg.checks.boundary_margin) {
    tc.status = ClusterStatus::kPartial;
  } else if (!(tc.extent > cfg.checks.min_height)) {
    tc.status = ClusterStatus::kTooShort;
  } else if (cfg.checks.taller_than_wide && !(tc.extent > tc.width)) {
    tc.status = ClusterStatus::kWiderThanTall;
  } else {
    tc.status = ClusterStatus::kAccepted;
  }
  if (tc.status == ClusterStatus::kTooFewPoints) return;

  // Stem: the mean of the cluster's bottom stem_depth metres, horizontally.
  Eigen::Vector3d stem_sum = Eigen::Vector3d::Zero();
  int stem_n = 0;
  for (int i : tc.indices) {
    const Eigen::Vector3f p = objects[i].getVector3fMap();
    if (p.dot(u) <= h_lo + cfg.measure.stem_depth) {
      stem_sum += p.cast<double>();
      ++stem_n;
    }
  }
  Eigen::Vector3f stem_mean = (stem_sum / std::max(1, stem_n)).cast<float>();
  const Eigen::Vector3f stem_h = stem_mean - u * stem_mean.dot(u);

  // Ground under the stem, along u: local ground points, else the plane, else the paper's offset.
  double ground = h_lo - cfg.height.offset;
  bool ground_known = false;
  if (res.ground_found) {
    const Eigen::Vector3f n = res.ground_plane.head<3>();
    const float nu = n.dot(u);
    if (std::fabs(nu) > 1e-3f) {
      ground = -(n.dot(stem_h) + res.ground_plane[3]) / nu;
      ground_known = true;
    }
  }
  if (cfg.height.reference == HeightReference::kLocal && res.ground && !res.ground->empty()) {
    std::vector<float> levels;
    const float r2 = static_cast<float>(cfg.height.ground_radius * cfg.height.ground_radius);
    for (const auto& g : res.ground->points) {
      const Eigen::Vector3f gp = g.getVector3fMap();
      const float gu = gp.dot(u);
      if ((gp - u * gu - stem_h).squaredNorm() <= r2) levels.push_back(gu);
    }
    if (static_cast<int>(levels.size()) >= cfg.height.ground_min_points) {
      ground = median(levels);
      ground_known = true;
    }
  }
  tc.ground_level = ground_known ? ground : kNaN;
  tc.stem = stem_h + u * static_cast<float>(ground);
  tc.distance = stem_h.norm();
  if (cfg.height.reference != HeightReference::kOffset && ground_known) tc.height = h_hi - ground;

  // Trunk diameter: width across the view of the slice at trunk_height above the ground, the
  // group of points (split at gaps) nearest the stem.
  if (cfg.measure.trunk) {
    std::vector<float> s;
    const double z0 = ground + cfg.measure.trunk_height - 0.5 * cfg.measure.trunk_band;
    const double z1 = z0 + cfg.measure.trunk_band;
    for (int i : tc.indices) {
      const Eigen::Vector3f p = objects[i].getVector3fMap();
      const float h = p.dot(u);
      if (h >= z0 && h <= z1) s.push_back(p.dot(across));
    }
    if (static_cast<int>(s.size()) >= cfg.measure.trunk_min_points) {
      std::sort(s.begin(), s.end());
      const float stem_a = stem_h.dot(across);
      std::size_t best_a = 0, best_b = 0;
      float best_d = std::numeric_limits<float>::max();
      for (std::size_t a = 0; a < s.size();) {
        std::size_t b = a + 1;
        while (b < s.size() && s[b] - s[b - 1] <= cfg.measure.trunk_gap) ++b;
        const float d = stem_a < s[a] ? s[a] - stem_a : (stem_a > s[b - 1] ? stem_a - s[b - 1] : 0.0f);
        if (d < best_d || (d == best_d && b - a > best_b - best_a)) {
          best_d = d;
          best_a = a;
          best_b = b;
        }
        a = b;
      }
      if (static_cast<int>(best_b - best_a) >= cfg.measure.trunk_min_points)
        tc.trunk_diameter = s[best_b - 1] - s[best_a];
    }
  }
  // Crown width: twice the widest reach across the view from the stem axis.
  if (cfg.measure.crown) {
    const float stem_a = stem_h.dot(across);
    tc.crown_width = 2.0 * std::max(a_hi - stem_a, stem_a - a_lo);
  }
}

}  // namespace

Result Pipeline::process(const Cloud& input, const FrameInfo& frame, bool keep) const {
  const Config& c = config_;
  Result res;
  res.input_points = input.size();
  const Roi roi = makeRoi(c.roi);
  if (c.height.axis == HeightAxis::kGravity) {
    res.up = frame.has_up ? frame.up.normalized() : upFromPitch(c.height.pitch_deg);
  } else {
    res.up = Eigen::Vector3f(0.0f, -1.0f, 0.0f);
  }
  const Timer total;
  auto stage = [&](const char* name, const Timer& t, std::size_t points) {
    res.stages.push_back({name, t.ms(), t.cpuMs(), points});
  };
  auto save = [&](const char* name, const Cloud::Ptr& cloud) {
    if (keep) res.stage_clouds[name] = Cloud::ConstPtr(new Cloud(*cloud));
  };

  Cloud::Ptr cur(new Cloud);
  if (c.order == Order::kPaper) {
    {
      Timer t;
      stages::removeNaN(input, *cur);
      stage("nan", t, cur->size());
    }
    if (c.voxel.enabled) {
      Timer t;
      Cloud::Ptr next(new Cloud);
      if (c.voxel.impl == Impl::kPcl)
        stages::voxelPcl(cur, c.voxel.leaf_size, *next);
      else
        stages::voxelGrid(*cur, c.voxel.leaf_size, *next);
      cur = next;
      stage("voxel", t, cur->size());
      save("voxel", cur);
    }
    {
      Timer t;
      Cloud::Ptr next(new Cloud);
      stages::cropRoi(*cur, roi, *next);
      cur = next;
      stage("roi", t, cur->size());
      save("roi", cur);
    }
  } else {
    // Crop first. With the voxel grid on, the first crop keeps a margin of two voxel diagonals
    // and the exact crop follows the voxel grid: every voxel whose centroid lies in the ROI then
    // has all its points, so the voxels and centroids are exactly those of the paper's order.
    const float margin = c.voxel.enabled ? static_cast<float>(2.0 * std::sqrt(3.0) * c.voxel.leaf_size) + 1e-4f : 0.0f;
    {
      Timer t;
      stages::removeNaNAndCrop(input, margin > 0.0f ? roi.grown(margin) : roi, *cur);
      stage("nan_roi", t, cur->size());
    }
    if (c.voxel.enabled) {
      Timer t;
      Cloud::Ptr next(new Cloud);
      if (c.voxel.impl == Impl::kPcl)
        stages::voxelPcl(cur, c.voxel.leaf_size, *next);
      else
        stages::voxelGrid(*cur, c.voxel.leaf_size, *next);
      stages::cropRoi(*next, roi, *cur);
      stage("voxel", t, cur->size());
      save("voxel", cur);
    }
    save("roi", cur);
  }
  if (c.outliers.enabled) {
    Timer t;
    Cloud::Ptr next(new Cloud);
    if (c.outliers.impl == Impl::kPcl)
      stages::outliersPcl(cur, c.outliers.mean_k, c.outliers.stddev_mul, *next);
    else
      stages::outliersGrid(*cur, c.outliers.mean_k, c.outliers.stddev_mul, *next,
                           c.voxel.enabled ? c.voxel.leaf_size : 0.0);
    cur = next;
    stage("outliers", t, cur->size());
    save("outliers", cur);
  }
  if (c.mls.enabled) {
    Timer t;
    Cloud::Ptr next(new Cloud);
    if (c.mls.impl == Impl::kPcl)
      stages::mlsPcl(cur, c.mls.search_radius, c.mls.polynomial_order, *next);
    else
      stages::mlsGrid(*cur, c.mls.search_radius, c.mls.polynomial_order, *next);
    cur = next;
    stage("mls", t, cur->size());
    save("mls", cur);
  }
  res.objects.reset(new Cloud);
  res.ground.reset(new Cloud);
  {
    Timer t;
    std::vector<int> inliers;
    if (c.ground.enabled)
      res.ground_found = c.ground.impl == Impl::kPcl
                             ? stages::groundPlane(cur, c.ground, res.up, res.ground_plane, inliers)
                             : stages::groundPlaneFast(cur, c.ground, res.up, res.ground_plane, inliers);
    if (res.ground_found) {
      stages::splitByIndices(*cur, inliers, *res.objects, *res.ground);
      res.ground_inliers = inliers.size();
    } else {
      *res.objects = *cur;
    }
    stage("ground", t, res.objects->size());
  }
  stages::Clusters clusters;
  {
    Timer t;
    if (c.cluster.search == ClusterSearch::kGrid)
      stages::clustersGrid(*res.objects, c.cluster.tolerance, clusters);
    else
      stages::clustersPcl(res.objects, c.cluster.tolerance, c.cluster.search == ClusterSearch::kKdTreeSorted,
                          clusters);
    if (c.cluster.merge_stacked)
      mergeStackedClusters(*res.objects, res.up, c.cluster.merge_gap, c.checks.min_points / 5, clusters);
    stage("clustering", t, clusters.size());
  }
  {
    Timer t;
    res.clusters.resize(clusters.size());
    for (std::size_t i = 0; i < clusters.size(); ++i) {
      TreeCluster& tc = res.clusters[i];
      tc.id = static_cast<int>(i);
      tc.indices = std::move(clusters[i]);
      analyse(c, roi, *res.objects, res, tc);
    }
    stage("checks", t, res.accepted());
  }
  res.total_ms = total.ms();
  res.total_cpu_ms = total.cpuMs();
  return res;
}

}  // namespace orchard_pcp
