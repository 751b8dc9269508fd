// Measures one cluster and runs the checks of sec. 6 in the paper's order.
#include "cluster_analysis.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "orchard_pcp/stages.h"

namespace orchard_pcp {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

double median(std::vector<float>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  double hi = v[m];
  if (v.size() % 2 == 1) return hi;
  double lo = *std::max_element(v.begin(), v.begin() + m);
  return 0.5 * (lo + hi);
}

// The cluster's lowest and highest point along the height axis, and its reach across the view.
struct Span {
  float h_lo, h_hi, a_lo, a_hi;
};

// Point count, box, centroid, extents and distance to the ROI boundary, in one pass.
Span measureShape(const Roi& roi, const Cloud& objects, const Eigen::Vector3f& u, const Eigen::Vector3f& across,
                  TreeCluster& tc) {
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
  return {h_lo, h_hi, a_lo, a_hi};
}

// The checks, in the paper's order (sec. 6): the first that fails names the status.
ClusterStatus checkStatus(const CheckConfig& checks, const TreeCluster& tc) {
  if (tc.point_count < static_cast<std::size_t>(checks.min_points)) return ClusterStatus::kTooFewPoints;
  if (tc.min_boundary_distance < checks.boundary_margin) return ClusterStatus::kPartial;
  if (!(tc.extent > checks.min_height)) return ClusterStatus::kTooShort;
  if (checks.taller_than_wide && !(tc.extent > tc.width)) return ClusterStatus::kWiderThanTall;
  return ClusterStatus::kAccepted;
}

// The stem axis: the mean of the cluster's bottom stem_depth metres, without its part along u.
Eigen::Vector3f stemAxis(const Cloud& objects, const std::vector<int>& indices, const Eigen::Vector3f& u, float h_lo,
                         double stem_depth) {
  Eigen::Vector3d stem_sum = Eigen::Vector3d::Zero();
  int stem_n = 0;
  for (int i : indices) {
    const Eigen::Vector3f p = objects[i].getVector3fMap();
    if (p.dot(u) <= h_lo + stem_depth) {
      stem_sum += p.cast<double>();
      ++stem_n;
    }
  }
  Eigen::Vector3f stem_mean = (stem_sum / std::max(1, stem_n)).cast<float>();
  return stem_mean - u * stem_mean.dot(u);
}

// Ground level along u under the stem.
struct GroundLevel {
  double level;
  bool known;
};

// The median level of the ground points within ground_radius of the stem axis, when at least
// ground_min_points are; else `fallback`.
GroundLevel localGround(const HeightConfig& height, const Cloud& ground_points, const Eigen::Vector3f& u,
                        const Eigen::Vector3f& stem_h, GroundLevel fallback) {
  std::vector<float> levels;
  const float r2 = static_cast<float>(height.ground_radius * height.ground_radius);
  for (const auto& g : ground_points.points) {
    const Eigen::Vector3f gp = g.getVector3fMap();
    const float gu = gp.dot(u);
    if ((gp - u * gu - stem_h).squaredNorm() <= r2) levels.push_back(gu);
  }
  if (static_cast<int>(levels.size()) >= height.ground_min_points) return {median(levels), true};
  return fallback;
}

// Ground under the stem, along u: local ground points, else the plane, else the paper's offset
// below the cluster's lowest point (not known).
GroundLevel groundUnderStem(const HeightConfig& height, const Result& res, const Eigen::Vector3f& u,
                            const Eigen::Vector3f& stem_h, float h_lo) {
  GroundLevel ground{h_lo - height.offset, false};
  if (res.ground_found) {
    const Eigen::Vector3f n = res.ground_plane.head<3>();
    const float nu = n.dot(u);
    if (std::fabs(nu) > 1e-3f) ground = {-(n.dot(stem_h) + res.ground_plane[3]) / nu, true};
  }
  if (height.reference == HeightReference::kLocal && res.ground && !res.ground->empty())
    ground = localGround(height, *res.ground, u, stem_h, ground);
  return ground;
}

// Width of the group of sorted values `s` (split where two neighbours are more than `gap`
// apart) nearest `stem_a` (ties: the larger group); NaN when it has fewer than min_points.
double nearestGroupWidth(const std::vector<float>& s, float stem_a, double gap, int min_points) {
  std::size_t best_a = 0, best_b = 0;
  float best_d = std::numeric_limits<float>::max();
  for (std::size_t a = 0; a < s.size();) {
    std::size_t b = a + 1;
    while (b < s.size() && s[b] - s[b - 1] <= gap) ++b;
    const float d = stem_a < s[a] ? s[a] - stem_a : (stem_a > s[b - 1] ? stem_a - s[b - 1] : 0.0f);
    if (d < best_d || (d == best_d && b - a > best_b - best_a)) {
      best_d = d;
      best_a = a;
      best_b = b;
    }
    a = b;
  }
  if (static_cast<int>(best_b - best_a) >= min_points) return s[best_b - 1] - s[best_a];
  return kNaN;
}

// Trunk diameter: width across the view of the slice at trunk_height above the ground, the
// group of points (split at gaps) nearest the stem; NaN when the slice has too few points.
double trunkDiameter(const MeasureConfig& measure, const Cloud& objects, const std::vector<int>& indices,
                     const Eigen::Vector3f& u, const Eigen::Vector3f& across, float stem_a, double ground) {
  std::vector<float> s;
  const double z0 = ground + measure.trunk_height - 0.5 * measure.trunk_band;
  const double z1 = z0 + measure.trunk_band;
  for (int i : indices) {
    const Eigen::Vector3f p = objects[i].getVector3fMap();
    const float h = p.dot(u);
    if (h >= z0 && h <= z1) s.push_back(p.dot(across));
  }
  if (static_cast<int>(s.size()) < measure.trunk_min_points) return kNaN;
  std::sort(s.begin(), s.end());
  return nearestGroupWidth(s, stem_a, measure.trunk_gap, measure.trunk_min_points);
}

}  // namespace

void analyseCluster(const Config& cfg, const Roi& roi, const Cloud& objects, const Result& res, TreeCluster& tc) {
  const Eigen::Vector3f u = res.up;
  const Eigen::Vector3f across = stages::acrossAxis(u);

  const Span span = measureShape(roi, objects, u, across, tc);
  tc.height = tc.extent + cfg.height.offset;
  tc.trunk_diameter = kNaN;
  tc.crown_width = kNaN;
  tc.ground_level = kNaN;
  tc.status = checkStatus(cfg.checks, tc);
  if (tc.status == ClusterStatus::kTooFewPoints) return;

  const Eigen::Vector3f stem_h = stemAxis(objects, tc.indices, u, span.h_lo, cfg.measure.stem_depth);
  const GroundLevel ground = groundUnderStem(cfg.height, res, u, stem_h, span.h_lo);
  tc.ground_level = ground.known ? ground.level : kNaN;
  tc.stem = stem_h + u * static_cast<float>(ground.level);
  tc.distance = stem_h.norm();
  if (cfg.height.reference != HeightReference::kOffset && ground.known) tc.height = span.h_hi - ground.level;

  const float stem_a = stem_h.dot(across);
  if (cfg.measure.trunk)
    tc.trunk_diameter = trunkDiameter(cfg.measure, objects, tc.indices, u, across, stem_a, ground.level);
  // Crown width: twice the widest reach across the view from the stem axis.
  if (cfg.measure.crown) tc.crown_width = 2.0 * std::max(span.a_hi - stem_a, stem_a - span.a_lo);
}

}  // namespace orchard_pcp
