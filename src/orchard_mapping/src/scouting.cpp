#include "orchard_mapping/scouting.h"

#include <cmath>
#include <sstream>

namespace orchard_mapping
{
namespace
{
constexpr double kPi = 3.14159265358979323846;
double deg2rad(double deg) { return deg * kPi / 180.0; }

// "" if lo < value < hi (or <= where closed), else a message naming the field and the range.
std::string checkRange(const char* name, double value, double lo, double hi, bool lo_closed, bool hi_closed,
                       const char* unit)
{
  bool ok = std::isfinite(value) && (lo_closed ? value >= lo : value > lo) && (hi_closed ? value <= hi : value < hi);
  if (ok)
    return "";
  std::ostringstream s;
  s << name << " = " << value << " " << unit << " is outside " << (lo_closed ? "[" : "(") << lo << ", " << hi
    << (hi_closed ? "]" : ")");
  return s.str();
}
}  // namespace

std::string ScoutingConfig::validate() const
{
  std::string e;
  if (!(e = checkRange("fov_horizontal_deg", fov_horizontal_deg, 0.0, 180.0, false, false, "deg")).empty())
    return e;
  if (!(e = checkRange("gimbal_angle_deg", gimbal_angle_deg, 0.0, 90.0, false, true, "deg")).empty())
    return e;
  if (!(e = checkRange("clearance", clearance, 0.0, 100.0, false, true, "m")).empty())
    return e;
  if (!(e = checkRange("margin", margin, 0.0, 1000.0, true, true, "m")).empty())
    return e;
  if (max_waypoints < 1 || max_waypoints > 10000000)
  {
    std::ostringstream s;
    s << "max_waypoints = " << max_waypoints << " is outside [1, 10000000]";
    return s.str();
  }
  return "";
}

std::string ScoutingField::validate() const
{
  std::string e;
  if (!(e = checkRange("field_length", length, 0.0, 1e5, false, true, "m")).empty())
    return e + " (empty field)";
  if (!(e = checkRange("field_width", width, 0.0, 1e5, false, true, "m")).empty())
    return e + " (empty field)";
  if (!(e = checkRange("tallest_tree", tallest_tree, 0.0, 1000.0, true, true, "m")).empty())
    return e;
  return "";
}

double stepLength(double fov_horizontal_deg, double gimbal_angle_deg, double drone_height, double tallest_tree)
{
  return 2.0 * std::tan(deg2rad(fov_horizontal_deg) / 2.0) * (drone_height - tallest_tree) /
         std::sin(deg2rad(gimbal_angle_deg));
}

double pathLength(const std::vector<ScoutingWaypoint>& waypoints)
{
  double length = 0.0;
  for (std::size_t i = 1; i < waypoints.size(); ++i)
    length += std::sqrt(std::pow(waypoints[i].x - waypoints[i - 1].x, 2) +
                        std::pow(waypoints[i].y - waypoints[i - 1].y, 2) +
                        std::pow(waypoints[i].z - waypoints[i - 1].z, 2));
  return length;
}

namespace
{
// Positions of n points SL apart whose SL-wide footprints cover [lo, hi], centred on it.
std::vector<double> coveringPositions(double lo, double hi, double step, std::size_t n)
{
  std::vector<double> out(n);
  const double centre = 0.5 * (lo + hi);
  for (std::size_t i = 0; i < n; ++i)
    out[i] = centre + (static_cast<double>(i) - 0.5 * static_cast<double>(n - 1)) * step;
  return out;
}

// Footprints needed to cover a span: ceil(span / step), at least 1. The small tolerance keeps an
// exact multiple (8.0000001 steps from rounding) from adding a whole extra line.
std::size_t footprintsFor(double span, double step)
{
  double n = std::ceil(span / step - 1e-9);
  return n < 1.0 ? 1 : static_cast<std::size_t>(n);
}
}  // namespace

std::string planScouting(const ScoutingField& field, const ScoutingConfig& config, ScoutingPlan* plan)
{
  std::string error = field.validate();
  if (error.empty())
    error = config.validate();
  if (!error.empty())
    return error;

  const double altitude = field.tallest_tree + config.clearance;
  const double step = stepLength(config.fov_horizontal_deg, config.gimbal_angle_deg, altitude, field.tallest_tree);
  // Validated inputs make step > 0; guard anyway so no caller can ever loop on a zero step.
  if (!(step > 0.0) || !std::isfinite(step))
  {
    std::ostringstream s;
    s << "step length " << step << " m from eq. 1 is not a positive finite number";
    return s.str();
  }

  const double x0 = -config.margin, x1 = field.length + config.margin;
  const double y0 = -config.margin, y1 = field.width + config.margin;
  const bool along_x = (x1 - x0) >= (y1 - y0);  // fewer, longer lines: fewer turns
  const double along_lo = along_x ? x0 : y0, along_hi = along_x ? x1 : y1;
  const double across_lo = along_x ? y0 : x0, across_hi = along_x ? y1 : x1;
  const std::size_t per_line = footprintsFor(along_hi - along_lo, step);
  const std::size_t lines = footprintsFor(across_hi - across_lo, step);
  if (static_cast<double>(per_line) * static_cast<double>(lines) > static_cast<double>(config.max_waypoints))
  {
    std::ostringstream s;
    s << "step length " << step << " m gives " << lines << " x " << per_line
      << " waypoints, more than max_waypoints = " << config.max_waypoints;
    return s.str();
  }

  const std::vector<double> along = coveringPositions(along_lo, along_hi, step, per_line);
  const std::vector<double> across = coveringPositions(across_lo, across_hi, step, lines);
  const double pitch = deg2rad(config.gimbal_angle_deg);

  ScoutingPlan out;
  out.step_length = step;
  out.altitude = altitude;
  out.lines = lines;
  out.per_line = per_line;
  out.lines_along_x = along_x;
  out.waypoints.reserve(lines * per_line);
  for (std::size_t j = 0; j < lines; ++j)
  {
    const bool forward = (j % 2 == 0);
    const double heading_along = forward ? 0.0 : kPi;  // along the line axis
    double yaw = along_x ? heading_along : heading_along + kPi / 2.0;
    if (yaw > kPi)
      yaw -= 2.0 * kPi;
    for (std::size_t k = 0; k < per_line; ++k)
    {
      const double a = along[forward ? k : per_line - 1 - k];
      ScoutingWaypoint w;
      w.x = along_x ? a : across[j];
      w.y = along_x ? across[j] : a;
      w.z = altitude;
      w.yaw = yaw;
      w.gimbal_pitch = pitch;
      out.waypoints.push_back(w);
    }
  }
  out.path_length = pathLength(out.waypoints);
  *plan = out;
  return "";
}

std::vector<ScoutingWaypoint> toMap(const std::vector<ScoutingWaypoint>& waypoints, const FieldPose& pose)
{
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  std::vector<ScoutingWaypoint> out = waypoints;
  for (auto& w : out)
  {
    const double x = w.x, y = w.y;
    w.x = pose.x + c * x - s * y;
    w.y = pose.y + s * x + c * y;
    w.yaw = std::atan2(std::sin(w.yaw + pose.yaw), std::cos(w.yaw + pose.yaw));
  }
  return out;
}

}  // namespace orchard_mapping
