// Fill the core Config structs from ROS parameters, each field defaulting to the struct's own value
// (voxblox's ros_params.h pattern), so config/*.yaml, the structs and the code agree.
#pragma once

#include <string>

#include <ros/node_handle.h>

#include "orchard_mapping/scouting.h"
#include "orchard_mapping/tree_localisation.h"

namespace orchard_mapping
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
  int v = static_cast<int>(*value);
  nh.param(name, v, v);
  *value = v < 0 ? 0 : static_cast<std::size_t>(v);
}
}  // namespace detail

inline ScoutingConfig readScoutingConfig(const ros::NodeHandle& nh)
{
  ScoutingConfig c;
  detail::read(nh, "fov_horizontal", &c.fov_horizontal_deg);
  detail::read(nh, "gimbal_angle", &c.gimbal_angle_deg);
  detail::read(nh, "clearance", &c.clearance);
  detail::read(nh, "margin", &c.margin);
  detail::read(nh, "max_waypoints", &c.max_waypoints);
  return c;
}

inline LocalisationConfig readLocalisationConfig(const ros::NodeHandle& nh)
{
  LocalisationConfig c;
  detail::read(nh, "ground_z", &c.ground_z);
  detail::read(nh, "ground_threshold", &c.ground_threshold);
  detail::read(nh, "cluster_tolerance", &c.cluster_tolerance);
  detail::read(nh, "min_cluster_voxels", &c.min_cluster_voxels);
  detail::read(nh, "min_tree_height", &c.min_tree_height);
  detail::read(nh, "min_tree_separation", &c.min_tree_separation);
  detail::read(nh, "top_local_radius", &c.top_local_radius);
  detail::read(nh, "centre_method", &c.centre_method);
  detail::read(nh, "top_band", &c.top_band);
  detail::read(nh, "top_radius", &c.top_radius);
  detail::read(nh, "stem_min_z", &c.stem_min_z);
  detail::read(nh, "stem_max_z", &c.stem_max_z);
  detail::read(nh, "stem_search_radius", &c.stem_search_radius);
  detail::read(nh, "stem_min_height", &c.stem_min_height);
  detail::read(nh, "stem_base_max_z", &c.stem_base_max_z);
  detail::read(nh, "stem_radius", &c.stem_radius);
  detail::read(nh, "row_tolerance", &c.row_tolerance);
  return c;
}

inline CollectionConfig readCollectionConfig(const ros::NodeHandle& nh)
{
  CollectionConfig c;
  detail::read(nh, "hfov", &c.hfov_deg);
  detail::read(nh, "vfov", &c.vfov_deg);
  detail::read(nh, "max_range", &c.max_range);
  detail::read(nh, "range_margin", &c.range_margin);
  detail::read(nh, "fov_margin", &c.fov_margin_deg);
  detail::read(nh, "drone_radius", &c.drone_radius);
  detail::read(nh, "clearance", &c.clearance);
  detail::read(nh, "min_altitude", &c.min_altitude);
  detail::read(nh, "altitude", &c.altitude);
  detail::read(nh, "default_row_spacing", &c.default_row_spacing);
  detail::read(nh, "camera_mount_x", &c.camera_mount_x);
  detail::read(nh, "camera_mount_z", &c.camera_mount_z);
  return c;
}

inline LanePassConfig readLanePassConfig(const ros::NodeHandle& nh)
{
  LanePassConfig c;
  detail::read(nh, "altitude", &c.altitude);
  detail::read(nh, "extension", &c.extension);
  detail::read(nh, "default_row_spacing", &c.default_row_spacing);
  return c;
}

}  // namespace orchard_mapping
