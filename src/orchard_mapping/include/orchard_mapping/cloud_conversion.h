// sensor_msgs/PointCloud2 -> points in the map frame, after orchard_plumbing's check of the
// message, and a cloud's insertion into the map with the sensor pose of a transform message.
// Written once here for every node of the package; no master needed, so the gtests exercise it
// directly.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <geometry_msgs/Transform.h>
#include <octomap/OcTree.h>
#include <sensor_msgs/PointCloud2.h>

#include "orchard_mapping/scan_insertion.h"  // RigidTransform, ScanInserter

namespace orchard_mapping
{
struct CloudFilter
{
  double min_z = -std::numeric_limits<double>::max();  ///< pointcloud_min_z, map frame (m)
  double max_z = std::numeric_limits<double>::max();   ///< pointcloud_max_z
};

struct CloudStats
{
  std::size_t points = 0;     ///< width * height
  std::size_t nonfinite = 0;  ///< NaN / Inf points (invalid pixels of an organized cloud)
  std::size_t filtered = 0;   ///< outside [min_z, max_z] in the map frame
  std::size_t kept = 0;
};

/// True when x, y, z are consecutive FLOAT32 fields and the rows have no padding, so the data can
/// be read in place as floats: *xyz = first x, *stride = point_step / 4 (call
/// orchard_plumbing::checkCloud first).
bool denseFloatXYZ(const sensor_msgs::PointCloud2& cloud, const float** xyz, std::size_t* stride);

/// Transforms the finite points inside the z filter into *xyz (3 floats per point, cleared
/// first). Returns "" or the reason the cloud is unusable (orchard_plumbing::checkCloud's, or no
/// finite point).
std::string cloudToMap(const sensor_msgs::PointCloud2& cloud, const RigidTransform& T_map_sensor,
                       const CloudFilter& filter, std::vector<float>* xyz, CloudStats* stats);

/// T_map_sensor of a transform message, in floats. False and *why for a zero or non-finite
/// rotation (orchard_plumbing::rotationMatrix).
bool toRigidTransform(const geometry_msgs::Transform& transform, RigidTransform* T_map_sensor, std::string* why);

/// Inserts a cloud that passed orchard_plumbing::checkCloud into the tree: read in place when its
/// x, y, z are dense floats (denseFloatXYZ), else converted by cloudToMap into *buffer first.
/// Returns "" or the reason nothing was inserted (no finite point, or cloudToMap's); *kept =
/// the points inserted (finite, inside the z filter).
std::string insertCloud(const sensor_msgs::PointCloud2& cloud, const RigidTransform& T_map_sensor,
                        const CloudFilter& filter, ScanInserter* inserter, octomap::OcTree* tree,
                        std::vector<float>* buffer, std::size_t* kept);

}  // namespace orchard_mapping
