// Fill PlannerConfig from ROS parameters, each field defaulting to the struct's own value
// (voxblox's ros_params.h pattern), so config/planner.yaml, the struct and the node agree.
#pragma once

#include <cstddef>
#include <string>

#include <ros/node_handle.h>

#include "orchard_planner/planner_config.h"

namespace orchard_planner
{
namespace detail
{
template <typename T>
inline void read(const ros::NodeHandle& nh, const std::string& name, T* value)
{
  nh.param(name, *value, *value);
}
inline void read(const ros::NodeHandle& nh, const std::string& name, std::size_t* value)
{
  double v = static_cast<double>(*value);
  nh.param(name, v, v);
  *value = v < 0.0 ? 0 : static_cast<std::size_t>(v);
}
}  // namespace detail

inline PlannerConfig readPlannerConfig(const ros::NodeHandle& nh)
{
  PlannerConfig c;
  detail::read(nh, "drone_radius", &c.drone_radius);
  detail::read(nh, "safety_margin", &c.safety_margin);
  detail::read(nh, "unknown_as_occupied", &c.unknown_as_occupied);
  detail::read(nh, "planner", &c.planner);
  detail::read(nh, "time_limit", &c.time_limit);
  detail::read(nh, "range", &c.range);
  detail::read(nh, "attempts", &c.attempts);
  detail::read(nh, "local_margin", &c.local_margin);
  detail::read(nh, "try_direct", &c.try_direct);
  detail::read(nh, "grid_cell", &c.grid_cell);
  detail::read(nh, "simplify", &c.simplify);
  detail::read(nh, "simplify_time", &c.simplify_time);
  detail::read(nh, "interpolation_step", &c.interpolation_step);
  detail::read(nh, "altitude_min", &c.altitude_min);
  detail::read(nh, "altitude_max", &c.altitude_max);
  detail::read(nh, "bounds_margin", &c.bounds_margin);
  detail::read(nh, "motion_check_fraction", &c.motion_check_fraction);
  detail::read(nh, "max_distance_map_cells", &c.max_distance_map_cells);
  return c;
}

}  // namespace orchard_planner
