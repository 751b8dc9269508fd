#include "orchard_planner/planner_config.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace orchard_planner
{
const std::vector<std::string>& plannerNames()
{
  static const std::vector<std::string> names = { "RRTConnect", "RRTstar", "InformedRRTstar", "BITstar" };
  return names;
}

namespace
{
std::string outside(const char* field, double value, const char* range)
{
  std::ostringstream s;
  s << field << " = " << value << ": must be in " << range;
  return s.str();
}

bool in(double v, double lo, double hi, bool lo_open, bool hi_open)
{
  if (!std::isfinite(v))
    return false;
  return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
}
}  // namespace

std::string PlannerConfig::validate() const
{
  if (!in(drone_radius, 0.0, 10.0, true, false))
    return outside("drone_radius", drone_radius, "(0, 10] m");
  if (!in(safety_margin, 0.0, 10.0, false, false))
    return outside("safety_margin", safety_margin, "[0, 10] m");
  const std::vector<std::string>& names = plannerNames();
  if (std::find(names.begin(), names.end(), planner) == names.end())
    return "planner = '" + planner + "': must be one of RRTConnect, RRTstar, InformedRRTstar, BITstar";
  if (!in(time_limit, 0.0, 600.0, true, false))
    return outside("time_limit", time_limit, "(0, 600] s");
  if (!in(range, 0.0, 1000.0, false, false))
    return outside("range", range, "[0, 1000] m (0 = OMPL's default)");
  if (attempts < 1 || attempts > 100)
    return outside("attempts", attempts, "[1, 100]");
  if (!in(local_margin, 0.0, 1000.0, false, false))
    return outside("local_margin", local_margin, "[0, 1000] m (0 = off)");
  if (grid_cell != 0.0 && !in(grid_cell, 0.05, 2.0, false, false))
    return outside("grid_cell", grid_cell, "0 (off) or [0.05, 2] m");
  if (!in(simplify_time, 0.0, 60.0, true, false))
    return outside("simplify_time", simplify_time, "(0, 60] s");
  if (!in(interpolation_step, 0.0, 10.0, true, false))
    return outside("interpolation_step", interpolation_step, "(0, 10] m");
  if (!in(altitude_min, -1000.0, 1000.0, false, true))
    return outside("altitude_min", altitude_min, "[-1000, 1000) m");
  if (!in(altitude_max, altitude_min, 1000.0, true, false))
  {
    std::ostringstream range;
    range << "(altitude_min = " << altitude_min << ", 1000] m";
    return outside("altitude_max", altitude_max, range.str().c_str());
  }
  if (!in(bounds_margin, 0.0, 100.0, false, false))
    return outside("bounds_margin", bounds_margin, "[0, 100] m");
  if (!in(motion_check_fraction, 0.0, 0.5, true, false))
    return outside("motion_check_fraction", motion_check_fraction, "(0, 0.5] of the voxel size");
  if (max_distance_map_cells < 10000 || max_distance_map_cells > 2000000000u)
    return outside("max_distance_map_cells", static_cast<double>(max_distance_map_cells), "[1e4, 2e9]");
  return "";
}

std::string PlannerConfig::describe() const
{
  std::ostringstream s;
  s << "drone_radius " << drone_radius << " m, safety_margin " << safety_margin << " m, unknown_as_occupied "
    << (unknown_as_occupied ? "true" : "false") << ", planner " << planner << ", time_limit " << time_limit
    << " s, range " << range << " m, attempts " << attempts << ", local_margin " << local_margin
    << " m, try_direct " << (try_direct ? "true" : "false") << ", grid_cell " << grid_cell << " m, simplify "
    << (simplify ? "true" : "false") << " (" << simplify_time << " s), interpolation_step " << interpolation_step
    << " m, altitude [" << altitude_min << ", " << altitude_max << "] m, bounds_margin " << bounds_margin
    << " m, motion_check_fraction " << motion_check_fraction << ", max_distance_map_cells "
    << max_distance_map_cells;
  return s.str();
}

}  // namespace orchard_planner
