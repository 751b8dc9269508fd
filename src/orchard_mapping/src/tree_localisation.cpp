#include "orchard_mapping/tree_localisation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <unordered_map>

namespace orchard_mapping
{
namespace
{
constexpr double kPi = 3.14159265358979323846;

std::string rangeError(const char* name, double value, const char* range)
{
  std::ostringstream s;
  s << name << " = " << value << " is outside " << range;
  return s.str();
}
bool inOpenClosed(double v, double lo, double hi) { return std::isfinite(v) && v > lo && v <= hi; }
bool inClosed(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }
bool inOpen(double v, double lo, double hi) { return std::isfinite(v) && v > lo && v < hi; }

double wrapHalfPi(double a)  // to (-pi/2, pi/2]
{
  while (a > kPi / 2.0)
    a -= kPi;
  while (a <= -kPi / 2.0)
    a += kPi;
  return a;
}

inline std::int64_t cellKey(std::int64_t i, std::int64_t j) { return (i << 32) ^ (j & 0xffffffffll); }

// Union-find over indices.
struct DisjointSets
{
  std::vector<std::size_t> parent;
  explicit DisjointSets(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::size_t find(std::size_t a)
  {
    while (parent[a] != a)
      a = parent[a] = parent[parent[a]];
    return a;
  }
  void unite(std::size_t a, std::size_t b)
  {
    a = find(a);
    b = find(b);
    if (a != b)
      parent[std::max(a, b)] = std::min(a, b);
  }
};

// Points of the plane bucketed in square cells, for radius queries.
class PlaneGrid
{
public:
  PlaneGrid(const std::vector<double>& x, const std::vector<double>& y, double cell) : x_(x), y_(y), cell_(cell)
  {
    for (std::size_t k = 0; k < x.size(); ++k)
      cells_[cellKey(index(x[k]), index(y[k]))].push_back(k);
  }
  // Calls f(k) for every point k within radius of (px, py) (radius <= cell).
  template <class F>
  void forNear(double px, double py, double radius, F f) const
  {
    const double r2 = radius * radius;
    const std::int64_t ci = index(px), cj = index(py);
    for (std::int64_t di = -1; di <= 1; ++di)
      for (std::int64_t dj = -1; dj <= 1; ++dj)
      {
        auto it = cells_.find(cellKey(ci + di, cj + dj));
        if (it == cells_.end())
          continue;
        for (std::size_t k : it->second)
        {
          const double dx = x_[k] - px, dy = y_[k] - py;
          if (dx * dx + dy * dy <= r2)
            f(k);
        }
      }
  }

private:
  std::int64_t index(double v) const { return static_cast<std::int64_t>(std::floor(v / cell_)); }
  const std::vector<double>& x_;
  const std::vector<double>& y_;
  double cell_;
  std::unordered_map<std::int64_t, std::vector<std::size_t>> cells_;
};

// One column of crown voxels (a cell of the ground plane at the map resolution).
struct Column
{
  double x = 0.0, y = 0.0;   // mean of its voxel centres
  double zmax = -std::numeric_limits<double>::infinity();
  std::vector<double> z;     // heights of its voxels
};

// One column of trunk-band voxels.
struct BandColumn
{
  std::int64_t i = 0, j = 0;
  double sx = 0.0, sy = 0.0;
  std::size_t count = 0;
  std::uint64_t levels = 0;  // bit k: a voxel at band level k
};
}  // namespace

std::string LocalisationConfig::validate() const
{
  if (!std::isfinite(ground_z))
    return rangeError("ground_z", ground_z, "finite numbers");
  if (!inOpenClosed(ground_threshold, 0.0, 10.0))
    return rangeError("ground_threshold", ground_threshold, "(0, 10] m");
  if (!inOpenClosed(cluster_tolerance, 0.0, 10.0))
    return rangeError("cluster_tolerance", cluster_tolerance, "(0, 10] m");
  if (min_cluster_voxels < 1 || min_cluster_voxels > 1000000000)
    return rangeError("min_cluster_voxels", static_cast<double>(min_cluster_voxels), "[1, 1e9]");
  if (!inClosed(min_tree_height, 0.0, 100.0))
    return rangeError("min_tree_height", min_tree_height, "[0, 100] m");
  if (!inOpenClosed(min_tree_separation, 0.0, 100.0))
    return rangeError("min_tree_separation", min_tree_separation, "(0, 100] m");
  if (centre_method != "bbox" && centre_method != "top" && centre_method != "stem" && centre_method != "auto")
    return "centre_method = '" + centre_method + "' is not one of bbox, top, stem, auto";
  if (!inOpenClosed(top_local_radius, 0.0, 10.0))
    return rangeError("top_local_radius", top_local_radius, "(0, 10] m");
  if (!inOpenClosed(top_band, 0.0, 10.0))
    return rangeError("top_band", top_band, "(0, 10] m");
  if (!inOpenClosed(top_radius, 0.0, 10.0))
    return rangeError("top_radius", top_radius, "(0, 10] m");
  if (!inClosed(stem_min_z, -10.0, 10.0))
    return rangeError("stem_min_z", stem_min_z, "[-10, 10] m");
  if (!(std::isfinite(stem_max_z) && stem_max_z > stem_min_z && stem_max_z <= 10.0))
    return rangeError("stem_max_z", stem_max_z, "(stem_min_z, 10] m");
  if (!inOpenClosed(stem_search_radius, 0.0, 10.0))
    return rangeError("stem_search_radius", stem_search_radius, "(0, 10] m");
  if (!inOpenClosed(stem_min_height, 0.0, 10.0))
    return rangeError("stem_min_height", stem_min_height, "(0, 10] m");
  if (!(std::isfinite(stem_base_max_z) && stem_base_max_z > stem_min_z && stem_base_max_z <= stem_max_z))
    return rangeError("stem_base_max_z", stem_base_max_z, "(stem_min_z, stem_max_z] m");
  if (!inOpenClosed(stem_radius, 0.0, 1.0))
    return rangeError("stem_radius", stem_radius, "(0, 1] m");
  if (!inOpenClosed(row_tolerance, 0.0, 100.0))
    return rangeError("row_tolerance", row_tolerance, "(0, 100] m");
  return "";
}

std::string CollectionConfig::validate() const
{
  if (!inOpen(hfov_deg, 0.0, 180.0))
    return rangeError("hfov_deg", hfov_deg, "(0, 180) deg");
  if (!inOpen(vfov_deg, 0.0, 180.0))
    return rangeError("vfov_deg", vfov_deg, "(0, 180) deg");
  if (!inOpenClosed(max_range, 0.0, 100.0))
    return rangeError("max_range", max_range, "(0, 100] m");
  if (!(std::isfinite(range_margin) && range_margin >= 0.0 && range_margin < max_range))
    return rangeError("range_margin", range_margin, "[0, max_range) m");
  if (!(inClosed(fov_margin_deg, 0.0, 30.0) && fov_margin_deg < 0.5 * std::min(hfov_deg, vfov_deg)))
    return rangeError("fov_margin_deg", fov_margin_deg, "[0, 30] deg and below half of each FoV");
  if (!inClosed(drone_radius, 0.0, 10.0))
    return rangeError("drone_radius", drone_radius, "[0, 10] m");
  if (!inClosed(clearance, 0.0, 10.0))
    return rangeError("clearance", clearance, "[0, 10] m");
  if (!inClosed(min_altitude, 0.0, 100.0))
    return rangeError("min_altitude", min_altitude, "[0, 100] m");
  if (!(std::isfinite(altitude) && altitude <= 100.0))
    return rangeError("altitude", altitude, "(-inf, 100] m (<= 0: half of each tree's height)");
  if (!std::isfinite(ground_z))
    return rangeError("ground_z", ground_z, "finite numbers");
  if (!inOpenClosed(default_row_spacing, 0.0, 100.0))
    return rangeError("default_row_spacing", default_row_spacing, "(0, 100] m");
  if (!inClosed(camera_mount_x, -1.0, 1.0))
    return rangeError("camera_mount_x", camera_mount_x, "[-1, 1] m");
  if (!inClosed(camera_mount_z, -1.0, 1.0))
    return rangeError("camera_mount_z", camera_mount_z, "[-1, 1] m");
  return "";
}

std::string LanePassConfig::validate() const
{
  if (!inOpenClosed(altitude, 0.0, 100.0))
    return rangeError("altitude", altitude, "(0, 100] m");
  if (!inClosed(extension, 0.0, 100.0))
    return rangeError("extension", extension, "[0, 100] m");
  if (!std::isfinite(ground_z))
    return rangeError("ground_z", ground_z, "finite numbers");
  if (!inOpenClosed(default_row_spacing, 0.0, 100.0))
    return rangeError("default_row_spacing", default_row_spacing, "(0, 100] m");
  return "";
}

// ---- rows ----------------------------------------------------------------------------------
namespace
{
// Rows as groups of point indices along the across coordinate, split where the gap exceeds tol.
std::vector<std::vector<std::size_t>> groupAcross(const std::vector<double>& across, double tol)
{
  std::vector<std::size_t> order(across.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return across[a] < across[b]; });
  std::vector<std::vector<std::size_t>> rows;
  for (std::size_t k = 0; k < order.size(); ++k)
  {
    if (k == 0 || across[order[k]] - across[order[k - 1]] > tol)
      rows.emplace_back();
    rows.back().push_back(order[k]);
  }
  return rows;
}

// Direction of the rows from the directions to each point's two nearest neighbours: neighbours
// along a row are closer than rows are apart (the paper's assumption, sec. 4.3). The mode of a
// smoothed histogram of those directions (mod 180 deg), refined by the mean of the doubled angles
// near it; so gaps (missing trees) that make some neighbours lie across the rows do not matter.
double neighbourDirection(const std::vector<double>& x, const std::vector<double>& y)
{
  const std::size_t n = x.size();
  const std::size_t k = std::min<std::size_t>(2, n - 1);
  std::vector<double> angles;
  for (std::size_t i = 0; i < n; ++i)
  {
    std::vector<std::pair<double, std::size_t>> d;
    d.reserve(n - 1);
    for (std::size_t j = 0; j < n; ++j)
      if (j != i)
        d.emplace_back(std::hypot(x[j] - x[i], y[j] - y[i]), j);
    std::partial_sort(d.begin(), d.begin() + k, d.end());
    for (std::size_t m = 0; m < k; ++m)
    {
      double a = std::atan2(y[d[m].second] - y[i], x[d[m].second] - x[i]);
      a = std::fmod(a + 2.0 * kPi, kPi);  // [0, pi)
      angles.push_back(a);
    }
  }
  const int bins = 180, half_window = 4;
  std::vector<double> hist(bins, 0.0);
  for (double a : angles)
    hist[std::min(bins - 1, static_cast<int>(a / kPi * bins))] += 1.0;
  int best = 0;
  double best_score = -1.0;
  for (int b = 0; b < bins; ++b)
  {
    double s = 0.0;
    for (int w = -half_window; w <= half_window; ++w)
      s += hist[(b + w + bins) % bins] * (half_window + 1 - std::abs(w));
    if (s > best_score)
    {
      best_score = s;
      best = b;
    }
  }
  const double mode = (best + 0.5) * kPi / bins;
  double sc = 0.0, ss = 0.0;
  for (double a : angles)
  {
    double diff = std::fabs(a - mode);
    diff = std::min(diff, kPi - diff);
    if (diff <= 10.0 * kPi / 180.0)
    {
      sc += std::cos(2.0 * a);
      ss += std::sin(2.0 * a);
    }
  }
  return wrapHalfPi(0.5 * std::atan2(ss, sc));
}
}  // namespace

void estimateRows(const std::vector<double>& x, const std::vector<double>& y, double row_tolerance,
                  double* direction, std::vector<int>* row_of)
{
  const std::size_t n = x.size();
  row_of->assign(n, 0);
  *direction = 0.0;
  if (n < 2)
    return;
  double a = neighbourDirection(x, y);
  std::vector<std::vector<std::size_t>> rows;
  std::vector<double> across(n);
  for (int iteration = 0; iteration < 3; ++iteration)
  {
    for (std::size_t i = 0; i < n; ++i)
      across[i] = -x[i] * std::sin(a) + y[i] * std::cos(a);
    rows = groupAcross(across, row_tolerance);
    // Pooled within-row scatter: its principal axis is the common row direction.
    double sxx = 0.0, sxy = 0.0, syy = 0.0;
    for (const auto& row : rows)
    {
      if (row.size() < 2)
        continue;
      double mx = 0.0, my = 0.0;
      for (std::size_t i : row)
      {
        mx += x[i];
        my += y[i];
      }
      mx /= row.size();
      my /= row.size();
      for (std::size_t i : row)
      {
        sxx += (x[i] - mx) * (x[i] - mx);
        sxy += (x[i] - mx) * (y[i] - my);
        syy += (y[i] - my) * (y[i] - my);
      }
    }
    if (sxx + syy <= 0.0)
      break;
    const double refined = wrapHalfPi(0.5 * std::atan2(2.0 * sxy, sxx - syy));
    const double change = std::fabs(wrapHalfPi(refined - a));
    a = refined;
    if (change < 1e-6)
      break;
  }
  for (std::size_t i = 0; i < n; ++i)
    across[i] = -x[i] * std::sin(a) + y[i] * std::cos(a);
  rows = groupAcross(across, row_tolerance);
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t i : rows[r])
      (*row_of)[i] = static_cast<int>(r);
  *direction = a;
}

// ---- trees ---------------------------------------------------------------------------------
std::string localiseTrees(const std::vector<Point3>& centers, double resolution, const LocalisationConfig& config,
                          Localisation* out)
{
  std::string error = config.validate();
  if (!error.empty())
    return error;
  if (!(std::isfinite(resolution) && resolution > 0.0))
    return rangeError("resolution", resolution, "(0, inf) m");

  Localisation result;
  result.input_voxels = centers.size();
  const double crown_z = config.ground_z + config.ground_threshold;
  const double band_lo = config.ground_z + config.stem_min_z, band_hi = config.ground_z + config.stem_max_z;
  const int band_levels = std::min(64, static_cast<int>(std::ceil((band_hi - band_lo) / resolution)));
  // Voxel heights a trunk column must hold (at most the band's, capped at the 64 a mask holds).
  const std::size_t stem_min_levels = static_cast<std::size_t>(
      std::min<double>(band_levels, std::max(1.0, std::round(config.stem_min_height / resolution))));
  // Band levels a trunk must reach down into (its base, seen from the side).
  const int stem_base_levels =
      std::max(1, std::min(band_levels, static_cast<int>(std::ceil((config.stem_base_max_z - config.stem_min_z) / resolution))));
  const std::uint64_t base_mask = stem_base_levels >= 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << stem_base_levels) - 1;

  // 1. Columns of crown voxels (ground removed) and of trunk-band voxels.
  std::unordered_map<std::int64_t, std::size_t> column_of, band_of;
  std::vector<Column> columns;
  std::vector<BandColumn> band;
  for (const Point3& p : centers)
  {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      continue;
    const std::int64_t i = static_cast<std::int64_t>(std::floor(p.x / resolution));
    const std::int64_t j = static_cast<std::int64_t>(std::floor(p.y / resolution));
    if (p.z >= band_lo && p.z < band_hi)
    {
      auto ins = band_of.emplace(cellKey(i, j), band.size());
      if (ins.second)
      {
        band.emplace_back();
        band.back().i = i;
        band.back().j = j;
      }
      BandColumn& b = band[ins.first->second];
      b.sx += p.x;
      b.sy += p.y;
      ++b.count;
      const int level = std::min(band_levels - 1, static_cast<int>(std::floor((p.z - band_lo) / resolution)));
      b.levels |= std::uint64_t(1) << std::max(0, level);
    }
    if (p.z < crown_z)
      continue;
    ++result.crown_voxels;
    auto ins = column_of.emplace(cellKey(i, j), columns.size());
    if (ins.second)
      columns.emplace_back();
    Column& c = columns[ins.first->second];
    c.x += p.x;  // summed here, averaged below
    c.y += p.y;
    c.zmax = std::max(c.zmax, p.z);
    c.z.push_back(p.z);
  }
  std::vector<double> cx(columns.size()), cy(columns.size());
  for (std::size_t k = 0; k < columns.size(); ++k)
  {
    columns[k].x /= columns[k].z.size();
    columns[k].y /= columns[k].z.size();
    cx[k] = columns[k].x;
    cy[k] = columns[k].y;
  }

  // 2. Euclidean clustering of the projected columns (sec. 4.3).
  DisjointSets sets(columns.size());
  {
    const double tol = config.cluster_tolerance * (1.0 + 1e-9);
    PlaneGrid grid(cx, cy, tol);
    for (std::size_t k = 0; k < columns.size(); ++k)
      grid.forNear(cx[k], cy[k], tol, [&](std::size_t m) {
        if (m > k)
          sets.unite(k, m);
      });
  }
  std::unordered_map<std::size_t, std::vector<std::size_t>> clusters_map;
  for (std::size_t k = 0; k < columns.size(); ++k)
    clusters_map[sets.find(k)].push_back(k);
  std::vector<std::vector<std::size_t>> clusters;
  for (auto& kv : clusters_map)
    clusters.push_back(std::move(kv.second));
  std::sort(clusters.begin(), clusters.end());  // deterministic order (by smallest column index)
  result.clusters = clusters.size();

  // 3. Reject small and low clusters; split clusters holding several crown tops.
  const double sep = config.min_tree_separation;
  PlaneGrid sep_grid(cx, cy, std::max(sep, config.top_local_radius));
  std::vector<std::vector<std::size_t>> trees_columns;
  std::vector<std::size_t> trees_top;  // the column each tree's top grows from
  for (const auto& cluster : clusters)
  {
    std::size_t voxels = 0;
    double zmax = -std::numeric_limits<double>::infinity();
    for (std::size_t k : cluster)
    {
      voxels += columns[k].z.size();
      zmax = std::max(zmax, columns[k].zmax);
    }
    if (voxels < config.min_cluster_voxels || zmax + 0.5 * resolution - config.ground_z < config.min_tree_height)
    {
      ++result.rejected_clusters;
      continue;
    }
    const std::size_t label = sets.find(cluster.front());
    // Tops: local maxima of the crown height (highest column within top_local_radius), then
    // non-maximum suppression: a top closer than min_tree_separation to a higher one is part of
    // that tree (a branch or a second leader clump), a farther one is another tree's crown.
    std::vector<std::size_t> candidates;
    for (std::size_t k : cluster)
    {
      if (columns[k].zmax + 0.5 * resolution - config.ground_z < config.min_tree_height)
        continue;
      bool is_max = true;
      sep_grid.forNear(cx[k], cy[k], config.top_local_radius, [&](std::size_t m) {
        if (!is_max || m == k || sets.find(m) != label)
          return;
        if (columns[m].zmax > columns[k].zmax || (columns[m].zmax == columns[k].zmax && m < k))
          is_max = false;
      });
      if (is_max)
        candidates.push_back(k);
    }
    std::sort(candidates.begin(), candidates.end(), [&](std::size_t a, std::size_t b) {
      return columns[a].zmax > columns[b].zmax || (columns[a].zmax == columns[b].zmax && a < b);
    });
    std::vector<std::size_t> tops;
    for (std::size_t k : candidates)
    {
      bool separate = true;
      for (std::size_t t : tops)
        separate &= std::hypot(cx[k] - cx[t], cy[k] - cy[t]) >= sep;
      if (separate)
        tops.push_back(k);
    }
    if (tops.size() <= 1)
    {
      trees_columns.push_back(cluster);
      std::size_t highest = cluster.front();
      for (std::size_t k : cluster)
        if (columns[k].zmax > columns[highest].zmax)
          highest = k;
      trees_top.push_back(tops.empty() ? highest : tops.front());
      continue;
    }
    ++result.split_clusters;
    std::vector<std::vector<std::size_t>> parts(tops.size());
    for (std::size_t k : cluster)
    {
      std::size_t best = 0;
      double best_d = std::numeric_limits<double>::infinity();
      for (std::size_t t = 0; t < tops.size(); ++t)
      {
        const double d = std::hypot(cx[k] - cx[tops[t]], cy[k] - cy[tops[t]]);
        if (d < best_d)
        {
          best_d = d;
          best = t;
        }
      }
      parts[best].push_back(k);
    }
    for (std::size_t t = 0; t < tops.size(); ++t)
    {
      trees_columns.push_back(std::move(parts[t]));
      trees_top.push_back(tops[t]);
    }
  }

  // 4. Per tree: bounding-box, top and stem centres; height; crown width.
  std::vector<double> bx(band.size()), by(band.size());
  for (std::size_t k = 0; k < band.size(); ++k)
  {
    bx[k] = (band[k].i + 0.5) * resolution;
    by[k] = (band[k].j + 0.5) * resolution;
  }
  PlaneGrid band_grid(bx, by, std::max(config.stem_search_radius, config.stem_radius) + 2.0 * resolution);
  auto neighbourhood = [&](std::size_t k, std::uint64_t* levels, std::size_t* count) {
    *levels = 0;
    *count = 0;
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj)
      {
        auto it = band_of.find(cellKey(band[k].i + di, band[k].j + dj));
        if (it == band_of.end())
          continue;
        *levels |= band[it->second].levels;
        *count += band[it->second].count;
      }
  };

  std::vector<std::size_t> part_of(columns.size(), trees_columns.size());
  for (std::size_t p = 0; p < trees_columns.size(); ++p)
    for (std::size_t k : trees_columns[p])
      part_of[k] = p;
  for (std::size_t part_index = 0; part_index < trees_columns.size(); ++part_index)
  {
    const std::vector<std::size_t>& part = trees_columns[part_index];
    MapTree tree;
    double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
    // The top of a split part is its own crown top, not the highest column of the part (which
    // may be a neighbour's flank that reaches across the split line).
    const std::size_t top_column = trees_top[part_index];
    for (std::size_t k : part)
    {
      tree.voxels += columns[k].z.size();
      xmin = std::min(xmin, cx[k]);
      xmax = std::max(xmax, cx[k]);
      ymin = std::min(ymin, cy[k]);
      ymax = std::max(ymax, cy[k]);
    }
    tree.bbox_x = 0.5 * (xmin + xmax);
    tree.bbox_y = 0.5 * (ymin + ymax);
    const double ztop = columns[top_column].zmax;
    tree.height = ztop + 0.5 * resolution - config.ground_z;

    // Top: the columns reaching within top_band of the highest voxel, 8-connected to the highest
    // column and within top_radius of it; their centroid (one weight per column: the middle of
    // the crown's top, whatever the number of voxels each column holds).
    {
      const std::int64_t ti = static_cast<std::int64_t>(std::floor(cx[top_column] / resolution));
      const std::int64_t tj = static_cast<std::int64_t>(std::floor(cy[top_column] / resolution));
      std::unordered_map<std::int64_t, bool> visited{ { cellKey(ti, tj), true } };
      std::vector<std::pair<std::int64_t, std::int64_t>> cells{ { ti, tj } };
      double sx = 0.0, sy = 0.0;
      std::size_t sn = 0;
      for (std::size_t head = 0; head < cells.size(); ++head)
      {
        const std::size_t k = column_of[cellKey(cells[head].first, cells[head].second)];
        sx += cx[k];
        sy += cy[k];
        ++sn;
        for (int di = -1; di <= 1; ++di)
          for (int dj = -1; dj <= 1; ++dj)
          {
            const std::int64_t ni = cells[head].first + di, nj = cells[head].second + dj;
            const std::int64_t key = cellKey(ni, nj);
            if (visited.count(key))
              continue;
            visited[key] = true;
            auto it = column_of.find(key);
            if (it == column_of.end() || part_of[it->second] != part_index)
              continue;
            if (columns[it->second].zmax < ztop - config.top_band - 1e-9)
              continue;
            if (std::hypot(cx[it->second] - cx[top_column], cy[it->second] - cy[top_column]) > config.top_radius)
              continue;
            cells.emplace_back(ni, nj);
          }
      }
      tree.top_x = sx / sn;
      tree.top_y = sy / sn;
    }

    // Stem: the band column near the top whose 3x3 neighbourhood spans the most voxel heights.
    std::size_t best = band.size(), best_count = 0, best_levels = 0;
    double best_d = std::numeric_limits<double>::infinity();
    band_grid.forNear(tree.top_x, tree.top_y, config.stem_search_radius, [&](std::size_t k) {
      std::uint64_t levels;
      std::size_t count;
      neighbourhood(k, &levels, &count);
      if (!(levels & base_mask))
        return;  // not reaching down to the base: branch bases or crown, not a trunk
      const std::size_t n_levels = static_cast<std::size_t>(__builtin_popcountll(levels));
      const double d = std::hypot(bx[k] - tree.top_x, by[k] - tree.top_y);
      if (n_levels > best_levels || (n_levels == best_levels && count > best_count) ||
          (n_levels == best_levels && count == best_count && d < best_d))
      {
        best = k;
        best_levels = n_levels;
        best_count = count;
        best_d = d;
      }
    });
    tree.stem_levels = best_levels;
    if (best < band.size() && best_levels >= stem_min_levels)
    {
      // Centroid of the band voxels within stem_radius, the disc moved to the centroid until it
      // settles (mean shift): the trunk's axis, not the centre of the column that won.
      double sx = bx[best], sy = by[best];
      for (int iteration = 0; iteration < 10; ++iteration)
      {
        double tx = 0.0, ty = 0.0;
        std::size_t tn = 0;
        band_grid.forNear(sx, sy, config.stem_radius, [&](std::size_t k) {
          tx += band[k].sx;
          ty += band[k].sy;
          tn += band[k].count;
        });
        if (tn == 0)
          break;
        const double moved = std::hypot(tx / tn - sx, ty / tn - sy);
        sx = tx / tn;
        sy = ty / tn;
        tree.has_stem = true;
        if (moved < 1e-4)
          break;
      }
      tree.stem_x = sx;
      tree.stem_y = sy;
    }

    const std::string& method = config.centre_method;
    if (method == "bbox")
    {
      tree.x = tree.bbox_x;
      tree.y = tree.bbox_y;
      tree.centre_source = "bbox";
    }
    else if ((method == "stem" || method == "auto") && tree.has_stem)
    {
      tree.x = tree.stem_x;
      tree.y = tree.stem_y;
      tree.centre_source = "stem";
    }
    else
    {
      tree.x = tree.top_x;
      tree.y = tree.top_y;
      tree.centre_source = "top";
    }
    double reach = 0.0;
    for (std::size_t k : part)
      reach = std::max(reach, std::hypot(cx[k] - tree.x, cy[k] - tree.y) + 0.5 * resolution);
    tree.crown_width = 2.0 * reach;
    result.trees.push_back(tree);
  }

  // 5. Rows, then ids row by row along the rows.
  std::vector<double> tx(result.trees.size()), ty(result.trees.size());
  for (std::size_t k = 0; k < result.trees.size(); ++k)
  {
    tx[k] = result.trees[k].x;
    ty[k] = result.trees[k].y;
  }
  std::vector<int> row_of;
  estimateRows(tx, ty, config.row_tolerance, &result.row_direction, &row_of);
  const double ca = std::cos(result.row_direction), sa = std::sin(result.row_direction);
  int n_rows = 0;
  for (int r : row_of)
    n_rows = std::max(n_rows, r + 1);
  std::vector<TreeRow> rows(n_rows);
  for (std::size_t k = 0; k < result.trees.size(); ++k)
    rows[row_of[k]].trees.push_back(k);
  std::vector<MapTree> ordered;
  for (int r = 0; r < n_rows; ++r)
  {
    TreeRow& row = rows[r];
    row.id = r;
    std::sort(row.trees.begin(), row.trees.end(), [&](std::size_t a, std::size_t b) {
      return tx[a] * ca + ty[a] * sa < tx[b] * ca + ty[b] * sa;
    });
    double across = 0.0;
    row.along_min = std::numeric_limits<double>::infinity();
    row.along_max = -row.along_min;
    std::vector<std::size_t> new_indices;
    for (std::size_t k : row.trees)
    {
      const double along = tx[k] * ca + ty[k] * sa;
      across += -tx[k] * sa + ty[k] * ca;
      row.along_min = std::min(row.along_min, along);
      row.along_max = std::max(row.along_max, along);
      MapTree t = result.trees[k];
      t.row = r;
      t.id = static_cast<std::uint32_t>(ordered.size());
      new_indices.push_back(ordered.size());
      ordered.push_back(t);
    }
    row.across = row.trees.empty() ? 0.0 : across / row.trees.size();
    row.trees = new_indices;
  }
  result.trees = ordered;
  result.rows = rows;
  *out = result;
  return "";
}

// ---- waypoints -----------------------------------------------------------------------------
namespace
{
double rowSpacingTowards(const Localisation& loc, int r, int side, double fallback)
{
  const int n = static_cast<int>(loc.rows.size());
  const int other = r + side;
  if (other >= 0 && other < n)
    return std::fabs(loc.rows[other].across - loc.rows[r].across);
  if (n >= 2)
  {
    std::vector<double> gaps;
    for (int k = 1; k < n; ++k)
      gaps.push_back(loc.rows[k].across - loc.rows[k - 1].across);
    std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
    return gaps[gaps.size() / 2];
  }
  return fallback;
}

double maxCrownWidth(const Localisation& loc, int r)
{
  double w = 0.0;
  if (r < 0 || r >= static_cast<int>(loc.rows.size()))
    return w;
  for (std::size_t k : loc.rows[r].trees)
    w = std::max(w, loc.trees[k].crown_width);
  return w;
}
}  // namespace

std::string collectionWaypoints(const Localisation& loc, const CollectionConfig& config,
                                std::vector<CollectionWaypoint>* out)
{
  std::string error = config.validate();
  if (!error.empty())
    return error;
  out->clear();
  const double a = loc.row_direction;
  const double ca = std::cos(a), sa = std::sin(a);
  const double half_v = (0.5 * config.vfov_deg - config.fov_margin_deg) * kPi / 180.0;
  const double half_h = (0.5 * config.hfov_deg - config.fov_margin_deg) * kPi / 180.0;
  const int n_rows = static_cast<int>(loc.rows.size());

  // Lane of each row: rows 2k and 2k+1 share the lane between them; a last even row uses its
  // outer lane. Lane index = row + 1 for side +1, row for side -1.
  struct Pass
  {
    int lane, row, side;
  };
  std::vector<Pass> passes;
  for (int r = 0; r < n_rows; ++r)
  {
    const int side = (r % 2 == 0) ? 1 : -1;
    passes.push_back(Pass{ r + (side > 0 ? 1 : 0), r, side });
  }
  std::stable_sort(passes.begin(), passes.end(), [](const Pass& p, const Pass& q) { return p.lane < q.lane; });

  bool forward = true;
  for (const Pass& pass : passes)
  {
    const TreeRow& row = loc.rows[pass.row];
    const double spacing = rowSpacingTowards(loc, pass.row, pass.side, config.default_row_spacing);
    const bool has_opposite = pass.row + pass.side >= 0 && pass.row + pass.side < n_rows;
    const double opposite_half_width = 0.5 * maxCrownWidth(loc, pass.row + pass.side);
    std::vector<std::size_t> order = row.trees;
    if (!forward)
      std::reverse(order.begin(), order.end());
    for (std::size_t k : order)
    {
      const MapTree& t = loc.trees[k];
      const double h = std::max(t.height, 0.0), w = std::max(t.crown_width, 0.0);
      double z = config.altitude > 0.0 ? config.altitude : 0.5 * h;
      z = std::max(z, config.min_altitude);
      // Whole tree in the vertical FoV (stem base and top on the tree axis), whole crown in the
      // horizontal FoV (its near face at d - w/2 spans w), tree axis inside the depth range.
      const double d_vertical = std::max(z, h - z) / std::tan(half_v);
      const double d_horizontal = 0.5 * w / std::tan(half_h) + 0.5 * w;
      const double d_need = std::max(d_vertical, d_horizontal);
      // d is the camera's stand-off; the body (the collision sphere) is camera_mount_x behind it.
      const double d_safe = 0.5 * w + config.drone_radius + config.clearance - config.camera_mount_x;
      double d_max = config.max_range - config.range_margin;
      if (has_opposite)
        d_max = std::min(d_max, spacing - opposite_half_width - config.drone_radius - config.clearance -
                                    config.camera_mount_x);
      CollectionWaypoint wp;
      wp.tree_id = t.id;
      wp.row = t.row;
      wp.side = pass.side;
      double d = std::max(d_need, d_safe);
      if (d > d_max)
      {
        wp.fits = false;
        d = std::max(d_max, d_safe);  // never closer than the crown allows
      }
      wp.stand_off = d;
      // Across unit vector (-sin a, cos a); the pose is on the pass side, facing the tree.
      const double ux = -sa * pass.side, uy = ca * pass.side;
      wp.pose.x = t.x + ux * (d + config.camera_mount_x);
      wp.pose.y = t.y + uy * (d + config.camera_mount_x);
      wp.pose.z = config.ground_z + z - config.camera_mount_z;
      wp.pose.yaw = std::atan2(-uy, -ux);
      out->push_back(wp);
    }
    forward = !forward;
  }
  return "";
}

std::string lanePassWaypoints(const Localisation& loc, const LanePassConfig& config, std::vector<Pose4>* out)
{
  std::string error = config.validate();
  if (!error.empty())
    return error;
  out->clear();
  const int n_rows = static_cast<int>(loc.rows.size());
  if (n_rows == 0)
    return "no rows to fly along";
  const double a = loc.row_direction, ca = std::cos(a), sa = std::sin(a);
  double along_lo = std::numeric_limits<double>::infinity(), along_hi = -along_lo;
  for (const TreeRow& row : loc.rows)
  {
    along_lo = std::min(along_lo, row.along_min);
    along_hi = std::max(along_hi, row.along_max);
  }
  along_lo -= config.extension;
  along_hi += config.extension;
  auto laneAcross = [&](int lane) {
    if (lane == 0)
      return loc.rows[0].across - 0.5 * rowSpacingTowards(loc, 0, -1, config.default_row_spacing);
    if (lane == n_rows)
      return loc.rows[n_rows - 1].across + 0.5 * rowSpacingTowards(loc, n_rows - 1, 1, config.default_row_spacing);
    return 0.5 * (loc.rows[lane - 1].across + loc.rows[lane].across);
  };
  bool forward = true;
  auto addPass = [&](int lane, int facing_side) {
    const double across = laneAcross(lane);
    const double s0 = forward ? along_lo : along_hi, s1 = forward ? along_hi : along_lo;
    // Facing +across (towards the row above the lane) is yaw a + pi/2.
    const double yaw = std::atan2(std::sin(a + facing_side * kPi / 2.0), std::cos(a + facing_side * kPi / 2.0));
    for (double s : { s0, s1 })
    {
      Pose4 p;
      p.x = s * ca - across * sa;
      p.y = s * sa + across * ca;
      p.z = config.ground_z + config.altitude;
      p.yaw = yaw;
      out->push_back(p);
    }
    forward = !forward;
  };
  for (int lane = 0; lane <= n_rows; ++lane)
  {
    if (lane > 0)
      addPass(lane, -1);  // the row below the lane
    if (lane < n_rows)
      addPass(lane, +1);  // the row above the lane
  }
  return "";
}

}  // namespace orchard_mapping
