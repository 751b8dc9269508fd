// The core Config structs from ROS parameters through orchard_plumbing's ParamReader: each field
// defaults to the struct's own value, so config/*.yaml, the structs and the code agree; a wrong
// type throws orchard_plumbing::ParamError. Ranges are the structs' validate().
#pragma once

#include <orchard_plumbing/params.h>

#include "orchard_mapping/tree_localisation.h"

namespace orchard_mapping
{
inline LocalisationConfig readLocalisationConfig(const orchard_plumbing::ParamReader& in)
{
  LocalisationConfig c;
  in.read("ground_z", &c.ground_z);
  in.read("ground_threshold", &c.ground_threshold);
  in.read("cluster_tolerance", &c.cluster_tolerance);
  in.read("min_cluster_voxels", &c.min_cluster_voxels);
  in.read("min_tree_height", &c.min_tree_height);
  in.read("min_tree_separation", &c.min_tree_separation);
  in.read("top_local_radius", &c.top_local_radius);
  in.read("centre_method", &c.centre_method);
  in.read("top_band", &c.top_band);
  in.read("top_radius", &c.top_radius);
  in.read("stem_min_z", &c.stem_min_z);
  in.read("stem_max_z", &c.stem_max_z);
  in.read("stem_search_radius", &c.stem_search_radius);
  in.read("stem_min_height", &c.stem_min_height);
  in.read("stem_base_max_z", &c.stem_base_max_z);
  in.read("stem_radius", &c.stem_radius);
  in.read("row_tolerance", &c.row_tolerance);
  return c;
}

// The keys under collection/ (pass in.scope("collection")).
inline CollectionConfig readCollectionConfig(const orchard_plumbing::ParamReader& in)
{
  CollectionConfig c;
  in.read("hfov", &c.hfov_deg);
  in.read("vfov", &c.vfov_deg);
  in.read("max_range", &c.max_range);
  in.read("range_margin", &c.range_margin);
  in.read("fov_margin", &c.fov_margin_deg);
  in.read("drone_radius", &c.drone_radius);
  in.read("clearance", &c.clearance);
  in.read("min_altitude", &c.min_altitude);
  in.read("altitude", &c.altitude);
  in.read("default_row_spacing", &c.default_row_spacing);
  in.read("camera_mount_x", &c.camera_mount_x);
  in.read("camera_mount_z", &c.camera_mount_z);
  return c;
}

// The keys under lane_pass/ (pass in.scope("lane_pass")).
inline LanePassConfig readLanePassConfig(const orchard_plumbing::ParamReader& in)
{
  LanePassConfig c;
  in.read("altitude", &c.altitude);
  in.read("extension", &c.extension);
  in.read("default_row_spacing", &c.default_row_spacing);
  return c;
}

}  // namespace orchard_mapping
