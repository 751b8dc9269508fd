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

// The checks, in the paper's order (sec. 6): the first that fails names the status. `cut_below`:
// the height cut off the bottom with the ground (ground/clearance), counted in the tree's height.
ClusterStatus checkStatus(const CheckConfig& checks, const TreeCluster& tc, double cut_below) {
  if (tc.point_count < static_cast<std::size_t>(checks.min_points)) return ClusterStatus::kTooFewPoints;
  if (tc.min_boundary_distance < checks.boundary_margin) return ClusterStatus::kPartial;
  if (!(tc.extent + cut_below > checks.min_height)) return ClusterStatus::kTooShort;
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

// [first, last) of the group of sorted values `s` (split where two neighbours are more than
// `gap` apart) nearest `stem_a` (ties: the larger group).
std::pair<std::size_t, std::size_t> nearestGroup(const std::vector<float>& s, float stem_a, double gap) {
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
  return {best_a, best_b};
}

// A point's position in the slice: across the view (a) and along the horizontal view (b).
struct SlicePoint {
  float a, b;
  bool operator<(const SlicePoint& o) const { return a < o.a; }
};

std::vector<float> acrossOf(const std::vector<SlicePoint>& s) {
  std::vector<float> a(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) a[i] = s[i].a;
  return a;
}

// The trunk slice's frame: height axis u, across, the horizontal view axis, and the band.
struct TrunkSlice {
  Eigen::Vector3f u, across, view;
  double z0, z1;
  bool take(const Eigen::Vector3f& p, SlicePoint& out) const {
    const float h = p.dot(u);
    if (!(h >= z0 && h <= z1)) return false;
    out = {p.dot(across), p.dot(view)};
    return true;
  }
};

// Median of the gaps between successive distinct sorted bearings: the angle of one pixel column.
double pixelPitch(const std::vector<double>& bearings) {
  std::vector<double> gaps;
  for (std::size_t i = 1; i < bearings.size(); ++i)
    if (bearings[i] - bearings[i - 1] > 1e-6) gaps.push_back(bearings[i] - bearings[i - 1]);
  if (gaps.size() < 3) return 0.0;
  std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
  return gaps[gaps.size() / 2];
}

// First and last bearing of the pixel columns (sorted bearings within half a pitch of each
// other) holding at least a quarter of the median column's points: a column of the silhouette has a
// point in most rows of the band (edge dropouts leave it fewer), one beyond it only the few
// flying pixels whose depth fell in.
std::pair<double, double> supportedSpan(const std::vector<double>& bearings, double pitch) {
  std::vector<std::pair<double, int>> columns;   // (mean bearing, points)
  for (std::size_t i = 0; i < bearings.size();) {
    std::size_t j = i + 1;
    double sum = bearings[i];
    while (j < bearings.size() && bearings[j] - bearings[j - 1] <= 0.5 * pitch) sum += bearings[j++];
    columns.push_back({sum / static_cast<double>(j - i), static_cast<int>(j - i)});
    i = j;
  }
  std::vector<float> support;
  for (const auto& c : columns) support.push_back(static_cast<float>(c.second));
  const double needed = 0.25 * median(support);
  std::size_t a = 0, b = columns.size();
  while (a + 1 < b && columns[a].second < needed) ++a;
  while (b > a + 1 && columns[b - 1].second < needed) --b;
  return {columns[a].first, columns[b - 1].first};
}

// One pass of silhouetteDiameter over (bearing, horizontal range) sorted by bearing: the stem's
// radius, the range of its front and the spread of that range (NaN radius when no group).
struct Silhouette {
  double radius = kNaN, front = kNaN, spread = 0.0;
};

Silhouette silhouettePass(const std::vector<std::pair<double, double>>& br, double stem_bearing, double gap,
                          int min_points) {
  Silhouette out;
  std::vector<float> bearings(br.size());
  double range_sum = 0.0;
  for (std::size_t i = 0; i < br.size(); ++i) bearings[i] = static_cast<float>(br[i].first), range_sum += br[i].second;
  const double gap_angle = gap / std::max(1e-3, range_sum / std::max<std::size_t>(1, br.size()));
  const auto g = nearestGroup(bearings, static_cast<float>(stem_bearing), gap_angle);
  if (static_cast<int>(g.second - g.first) < min_points) return out;
  std::vector<double> group_bearings;
  for (std::size_t i = g.first; i < g.second; ++i) group_bearings.push_back(br[i].first);
  const double pitch = pixelPitch(group_bearings);
  const auto span = supportedSpan(group_bearings, pitch);
  const double lo = span.first, hi = span.second;
  std::vector<float> central;
  for (std::size_t i = g.first; i < g.second; ++i)
    if (std::fabs(br[i].first - 0.5 * (lo + hi)) <= 0.25 * (hi - lo)) central.push_back(static_cast<float>(br[i].second));
  const double half = 0.5 * (hi - lo + pitch);
  if (central.empty() || !(half > 0.0) || half >= 0.5 * M_PI) return out;
  out.front = median(central);
  std::vector<float> deviation;
  for (float r : central) deviation.push_back(std::fabs(r - static_cast<float>(out.front)));
  out.spread = 1.4826 * median(deviation);
  const double s = std::sin(half);
  out.radius = out.front * s / (1.0 - s);
  return out;
}

// A stem's diameter from its silhouette: the bearings of the raw points (depth noise and the
// flying pixels at its edges move points along their rays, never across them), the angle the
// group spans plus one pixel column (its extreme pixels' centres lie within the silhouette),
// and its distance, the median range of the group's central half (the front of the stem). A
// second pass leaves out the points deeper than the stem's sides can be (its front + radius +
// 3 sigma of the range noise): the flying pixels, whose bearings lie up to a pixel outside it.
double silhouetteDiameter(const std::vector<SlicePoint>& pts, double stem_bearing, double gap, int min_points) {
  std::vector<std::pair<double, double>> br;   // (bearing, horizontal range)
  br.reserve(pts.size());
  for (const SlicePoint& q : pts) br.push_back({std::atan2(q.a, q.b), std::hypot(q.a, q.b)});
  std::sort(br.begin(), br.end());
  const Silhouette first = silhouettePass(br, stem_bearing, gap, min_points);
  if (!std::isfinite(first.radius)) return kNaN;
  const double deepest = first.front + first.radius + 3.0 * first.spread;
  std::vector<std::pair<double, double>> kept;
  for (const auto& x : br)
    if (x.second <= deepest) kept.push_back(x);
  const Silhouette second = silhouettePass(kept, stem_bearing, gap, min_points);
  return 2.0 * (std::isfinite(second.radius) ? second.radius : first.radius);
}

// The group of raw points (the frame's own pixels, before the voxel grid and the smoothing,
// whose centroids sit up to half a voxel inside the silhouette) where the cluster's trunk group
// lies, within `margin`; its silhouette diameter, or NaN.
double rawTrunkWidth(const MeasureConfig& measure, const Cloud& raw, const TrunkSlice& slice,
                     const std::vector<SlicePoint>& group, float stem_a, float stem_b, float margin) {
  float a_lo = group.front().a, a_hi = group.back().a, b_lo = group.front().b, b_hi = b_lo;
  for (const SlicePoint& q : group) {
    b_lo = std::min(b_lo, q.b);
    b_hi = std::max(b_hi, q.b);
  }
  std::vector<SlicePoint> s;
  SlicePoint q;
  for (const auto& p : raw.points)
    if (slice.take(p.getVector3fMap(), q) && q.a >= a_lo - margin && q.a <= a_hi + margin && q.b >= b_lo - margin &&
        q.b <= b_hi + margin)
      s.push_back(q);
  if (static_cast<int>(s.size()) < measure.trunk_min_points) return kNaN;
  return silhouetteDiameter(s, std::atan2(stem_a, stem_b), measure.trunk_gap, measure.trunk_min_points);
}

// Trunk diameter: width across the view of the slice at trunk_height above the ground, the
// group of points (split at gaps) nearest the stem, measured on the frame's raw points where
// the result keeps them (Result::raw); NaN when the slice has too few points.
double trunkDiameter(const MeasureConfig& measure, const Result& res, const Cloud* raw, const std::vector<int>& indices,
                     const TrunkSlice& slice, float stem_a, float stem_b, float margin) {
  std::vector<SlicePoint> s;
  SlicePoint q;
  for (int i : indices)
    if (slice.take((*res.objects)[i].getVector3fMap(), q)) s.push_back(q);
  if (static_cast<int>(s.size()) < measure.trunk_min_points) return kNaN;
  std::sort(s.begin(), s.end());
  const std::vector<float> a = acrossOf(s);
  const auto g = nearestGroup(a, stem_a, measure.trunk_gap);
  if (static_cast<int>(g.second - g.first) < measure.trunk_min_points) return kNaN;
  if (raw && !raw->empty()) {
    const double w = rawTrunkWidth(measure, *raw, slice, std::vector<SlicePoint>(s.begin() + g.first,
                                                                                    s.begin() + g.second),
                                   stem_a, stem_b, margin);
    if (std::isfinite(w)) return w;
  }
  return a[g.second - 1] - a[g.first];
}

// The raw points within `margin` of the cluster's points in `slice` (across, along the view, and
// in height): all that any band of the stem may use.
void rawNearStem(const Cloud& raw, const Cloud& objects, const std::vector<int>& indices, const TrunkSlice& slice,
                 float margin, Cloud& near) {
  float a_lo = std::numeric_limits<float>::max(), a_hi = -a_lo, b_lo = a_lo, b_hi = -a_lo;
  SlicePoint q;
  for (int i : indices)
    if (slice.take(objects[i].getVector3fMap(), q)) {
      a_lo = std::min(a_lo, q.a), a_hi = std::max(a_hi, q.a);
      b_lo = std::min(b_lo, q.b), b_hi = std::max(b_hi, q.b);
    }
  for (const auto& p : raw.points)
    if (slice.take(p.getVector3fMap(), q) && q.a >= a_lo - margin && q.a <= a_hi + margin && q.b >= b_lo - margin &&
        q.b <= b_hi + margin)
      near.push_back(p);
}

// The trunk's diameter at trunk_height, from bands up the stem: ground vegetation beside the stem
// widens the lowest bands, scaffolds the highest, the stem itself keeps its width. The lowest band
// within trunk_agreement of the bands' lower third gives it (NaN when none does).
double stemDiameter(const MeasureConfig& measure, const Result& res, const std::vector<int>& indices,
                    TrunkSlice slice, float stem_a, float stem_b, float margin) {
  std::vector<double> d;
  const double step = 0.5 * measure.trunk_band;
  const int bands = std::max(1, measure.trunk_bands);
  TrunkSlice all = slice;   // every band: the raw points near this stem are gathered once
  all.z1 += (bands - 1) * step;
  Cloud near;
  if (res.raw) rawNearStem(*res.raw, *res.objects, indices, all, margin, near);
  for (int k = 0; k < bands; ++k) {
    TrunkSlice band = slice;
    band.z0 += k * step;
    band.z1 += k * step;
    d.push_back(trunkDiameter(measure, res, res.raw ? &near : nullptr, indices, band, stem_a, stem_b, margin));
  }
  std::vector<float> finite;
  for (double x : d)
    if (std::isfinite(x)) finite.push_back(static_cast<float>(x));
  if (finite.empty()) return kNaN;
  // What widens a band only adds to it: the reference is the lower third of the bands.
  std::sort(finite.begin(), finite.end());
  const double ref = finite[(finite.size() - 1) / 3];
  for (double x : d)
    if (std::isfinite(x) && std::fabs(x - ref) <= measure.trunk_agreement * ref) return x;
  return kNaN;
}

// Whether a cluster not seen whole shows its stem where it is measured: the ground under it known,
// the cluster reaching down to the lowest band and a band's thickness above the highest (a stem
// goes on up; a clump of grass or a clod beside it does not), and every point of the bands
// (trunk_bands of them up the stem) at least boundary_margin inside the ROI (no band cut by the
// image's edge).
bool stemInView(const Config& cfg, const Roi& roi, const Cloud& objects, const TreeCluster& tc,
                const GroundLevel& ground, float h_lo, const TrunkSlice& slice) {
  if (!ground.known || h_lo > slice.z0) return false;
  TrunkSlice all = slice;
  all.z1 += (std::max(1, cfg.measure.trunk_bands) - 1) * 0.5 * cfg.measure.trunk_band;
  if (h_lo + tc.extent < all.z1 + cfg.measure.trunk_band) return false;
  SlicePoint q;
  int in_bands = 0;
  for (int i : tc.indices) {
    const Eigen::Vector3f p = objects[i].getVector3fMap();
    if (!all.take(p, q)) continue;
    ++in_bands;
    if (roi.boundaryDistance(p) < cfg.checks.boundary_margin) return false;
  }
  return in_bands >= cfg.measure.trunk_min_points;
}

// The widest horizontal distance of a cluster point from the stem axis. stem_h, the mean of the
// stem's visible front, lies pi/4 of the trunk's radius before its axis (the mean depth of a
// cylinder's visible half): the axis is moved back by that where the diameter is known.
double horizontalReach(const Cloud& objects, const std::vector<int>& indices, const Eigen::Vector3f& u,
                       const Eigen::Vector3f& stem_h, double trunk_diameter) {
  Eigen::Vector3f axis = stem_h;
  Eigen::Vector3f away = stem_h - u * stem_h.dot(u);   // horizontally from the camera to the stem
  if (std::isfinite(trunk_diameter) && away.norm() > 0.0f)
    axis += away.normalized() * static_cast<float>(0.25 * M_PI * 0.5 * trunk_diameter);
  float reach = 0.0f;
  for (int i : indices) {
    Eigen::Vector3f d = objects[i].getVector3fMap() - axis;
    d -= u * d.dot(u);
    reach = std::max(reach, d.norm());
  }
  return reach;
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
  tc.status = checkStatus(cfg.checks, tc, res.ground_clearance_removed > 0 ? cfg.ground.clearance : 0.0);
  const bool whole = tc.status == ClusterStatus::kAccepted;
  const bool maybe_stem = !whole && cfg.measure.trunk && cfg.measure.trunk_views &&
                          tc.point_count >= static_cast<std::size_t>(cfg.measure.trunk_view_min_points);
  if (tc.status == ClusterStatus::kTooFewPoints && !maybe_stem) return;

  const Eigen::Vector3f stem_h = stemAxis(objects, tc.indices, u, span.h_lo, cfg.measure.stem_depth);
  const GroundLevel ground = groundUnderStem(cfg.height, res, u, stem_h, span.h_lo);
  tc.ground_level = ground.known ? ground.level : kNaN;
  tc.stem = stem_h + u * static_cast<float>(ground.level);
  tc.distance = stem_h.norm();
  if (cfg.height.reference != HeightReference::kOffset && ground.known) tc.height = span.h_hi - ground.level;

  const float stem_a = stem_h.dot(across);
  // The stem's silhouette costs a pass over the frame's raw points: only for the trees kept and
  // the stems seen alone.
  const double z0 = ground.level + cfg.measure.trunk_height - 0.5 * cfg.measure.trunk_band;
  const TrunkSlice slice{u, across, u.cross(across).normalized(), z0, z0 + cfg.measure.trunk_band};
  if (cfg.measure.trunk && (whole || (maybe_stem && stemInView(cfg, roi, objects, tc, ground, span.h_lo, slice)))) {
    const float margin = cfg.voxel.enabled ? static_cast<float>(cfg.voxel.leaf_size) : 0.0f;
    tc.trunk_diameter = stemDiameter(cfg.measure, res, tc.indices, slice, stem_a, stem_h.dot(slice.view), margin);
    tc.trunk_view = !whole && std::isfinite(tc.trunk_diameter);
  }
  if (!whole && tc.status == ClusterStatus::kTooFewPoints) return;
  if (cfg.measure.crown)
    tc.crown_width = 2.0 * (cfg.measure.crown_reach == CrownReach::kHorizontal
                                ? horizontalReach(objects, tc.indices, u, stem_h, tc.trunk_diameter)
                                : std::max(span.a_hi - stem_a, stem_a - span.a_lo));
}

}  // namespace orchard_pcp
