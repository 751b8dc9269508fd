// PlannerConfig from ROS parameters through orchard_plumbing's ParamReader: each field defaults to
// the struct's own value, so config/planner.yaml, the struct and the node agree; a wrong type
// throws orchard_plumbing::ParamError. Ranges are PlannerConfig::validate().
#pragma once

#include <orchard_plumbing/params.h>

#include "orchard_planner/planner_config.h"

namespace orchard_planner
{
inline PlannerConfig readPlannerConfig(const orchard_plumbing::ParamReader& in)
{
  PlannerConfig c;
  in.read("drone_radius", &c.drone_radius);
  in.read("safety_margin", &c.safety_margin);
  in.read("unknown_as_occupied", &c.unknown_as_occupied);
  in.read("planner", &c.planner);
  in.read("time_limit", &c.time_limit);
  in.read("range", &c.range);
  in.read("attempts", &c.attempts);
  in.read("local_margin", &c.local_margin);
  in.read("try_direct", &c.try_direct);
  in.read("grid_cell", &c.grid_cell);
  in.read("simplify", &c.simplify);
  in.read("simplify_time", &c.simplify_time);
  in.read("interpolation_step", &c.interpolation_step);
  in.read("altitude_min", &c.altitude_min);
  in.read("altitude_max", &c.altitude_max);
  in.read("bounds_margin", &c.bounds_margin);
  in.read("motion_check_fraction", &c.motion_check_fraction);
  in.read("max_distance_map_cells", &c.max_distance_map_cells);
  return c;
}

}  // namespace orchard_planner
