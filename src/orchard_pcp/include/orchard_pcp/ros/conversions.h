// Message <-> core conversions of orchard_pcp, written once (STYLE.md 4): validation of incoming
// clouds and depth images, PointCloud2 / depth image -> pcl cloud, results -> detections, markers
// and debug clouds. Pure functions: no master, no node handle (tested by gtest alone).
#pragma once

#include <orchard_msgs/TreeDetectionArray.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Header.h>
#include <visualization_msgs/MarkerArray.h>

#include <Eigen/Geometry>
#include <string>

#include "orchard_pcp/pipeline.h"

namespace orchard_pcp {
namespace conversions {

// Largest cloud accepted (points): far beyond any RGB-D camera, small enough to refuse garbage.
constexpr std::uint64_t kMaxPoints = 50000000ULL;

// Validates (orchard_plumbing::checkCloud, and at most kMaxPoints) and copies x, y, z (float32 or float64 fields) into `out`, keeping
// width x height (organized clouds stay organized). A cloud without a single finite point is
// refused too ("no valid point"). Returns false and the reason.
bool toCloud(const sensor_msgs::PointCloud2& msg, Cloud& out, std::string& reason);

// Depth image (16UC1 / mono16 in `depth_scale` m per unit, realsense-ros: 0.001; or 32FC1 in m)
// and its camera_info (K through image_geometry's PinholeCameraModel) -> organized cloud in the image's optical frame (NaN where depth is 0, NaN,
// or outside [min_depth, max_depth]). Returns false and the reason.
bool depthToCloud(const sensor_msgs::Image& depth, const sensor_msgs::CameraInfo& info, double depth_scale,
                  double min_depth, double max_depth, Cloud& out, std::string& reason);

// Accepted clusters as orchard_msgs/TreeDetection (method "pcp", confidence 1, position = stem at
// ground level, height, width = crown width, trunk diameter, distance, point count, tree_id -1).
// With T_target_cloud, positions are transformed into the target frame (header.frame_id must
// then be the target frame's name). With trunk_views, also the stems measured alone
// (TreeCluster::trunk_view): height and width NaN, only the trunk diameter.
orchard_msgs::TreeDetectionArray toDetections(const Result& result, const std_msgs::Header& header,
                                              double processing_time,
                                              const Eigen::Isometry3d* T_target_cloud = nullptr,
                                              bool trunk_views = false);

// Boxes of the accepted (green) and rejected (grey, with the reason) clusters of >= min_points,
// and a label with the height; the first marker deletes the previous frame's.
visualization_msgs::MarkerArray toMarkers(const Result& result, const std_msgs::Header& header,
                                          std::size_t min_points, double lifetime);

// x, y, z float32 PointCloud2 (unorganized unless the cloud is).
void toMsg(const Cloud& cloud, const std_msgs::Header& header, sensor_msgs::PointCloud2& msg);
// x, y, z, rgb cloud of the clusters with >= min_points: accepted ones in a colour per cluster,
// rejected ones grey.
void clustersToMsg(const Result& result, const std_msgs::Header& header, std::size_t min_points,
                   sensor_msgs::PointCloud2& msg);

}  // namespace conversions
}  // namespace orchard_pcp
