// Waypoints from a localisation: one data-collection pose per tree in the lane beside its row
// (the paper's figure 5) and the lane pass that maps the trunks.
#include <algorithm>
#include <cmath>
#include <limits>

#include "localisation/angles.h"
#include "localisation/ranges.h"
#include "orchard_mapping/tree_localisation.h"

namespace orchard_mapping
{
using localisation::inClosed;
using localisation::inOpen;
using localisation::inOpenClosed;
using localisation::kPi;
using localisation::rangeError;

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
