// The paper's point cloud pipeline (section 6, figure 6) for apple tree detection and height:
//   NaN removal -> voxel grid -> ROI crop -> statistical outlier removal -> MLS resampling ->
//   RANSAC ground plane removal -> Euclidean clustering -> cluster checks (>= 250 points, not
//   within 5 cm of the ROI boundary, taller than 1.25 m, taller than wide) -> height =
//   max Y - min Y + 0.30 m in the camera's optical frame.
// Beyond the paper (options, see config.h): height along gravity, height above a local ground
// estimate, trunk diameter and crown width.
//
// ROS-free: PCL and Eigen only. Input: a cloud in an optical frame (x right, y down, z forward),
// organized or not, NaN for invalid points.
#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "orchard_pcp/config.h"

namespace orchard_pcp {

using Point = pcl::PointXYZ;
using Cloud = pcl::PointCloud<Point>;

// What the pipeline knows about the frame beyond the points.
struct FrameInfo {
  // World "up" (against gravity) in the cloud's frame, unit; used when height/axis is gravity.
  // Unset: from height/pitch_deg.
  bool has_up = false;
  Eigen::Vector3f up = Eigen::Vector3f(0.0f, -1.0f, 0.0f);
};

enum class ClusterStatus { kAccepted, kTooFewPoints, kPartial, kTooShort, kWiderThanTall };
const char* statusName(ClusterStatus s);

struct StageTiming {
  std::string name;     // nan, voxel, roi, outliers, mls, ground, clustering, checks
  double ms = 0.0;          // wall time
  double cpu_ms = 0.0;      // CPU time of the calling thread (robust on a shared machine)
  std::size_t points = 0;   // points after the stage (clusters for clustering)
};

struct TreeCluster {
  int id = 0;                              // index in Result::clusters (largest first)
  ClusterStatus status = ClusterStatus::kAccepted;
  std::size_t point_count = 0;
  double height = 0.0;                     // estimated tree height (m), per height/* options
  double extent = 0.0;                     // max - min along the height axis (m)
  double width = 0.0;                      // extent across the view, horizontal (m)
  double min_boundary_distance = 0.0;      // closest point to the ROI boundary (m)
  double trunk_diameter = 0.0;             // m, NaN when not measured
  bool trunk_view = false;                 // trunk_diameter from a view of the stem alone (tree not whole)
  double crown_width = 0.0;                // m, NaN when not measured
  double ground_level = 0.0;               // ground under the stem along the height axis (m), NaN unknown
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  Eigen::Vector3f min = Eigen::Vector3f::Zero();  // axis-aligned box in the cloud's frame
  Eigen::Vector3f max = Eigen::Vector3f::Zero();
  Eigen::Vector3f stem = Eigen::Vector3f::Zero();  // stem at ground level, cloud frame
  double distance = 0.0;                   // horizontal camera-to-stem distance (m)
  std::vector<int> indices;                // into Result::objects
};

struct Result {
  std::vector<StageTiming> stages;
  double total_ms = 0.0;        // wall
  double total_cpu_ms = 0.0;    // thread CPU time
  std::size_t input_points = 0;
  bool ground_found = false;
  Eigen::Vector4f ground_plane = Eigen::Vector4f::Zero();  // a x + b y + c z + d = 0, normal up
  std::size_t ground_inliers = 0;
  std::size_t ground_clearance_removed = 0;  // points within ground/clearance above the plane
  Eigen::Vector3f up = Eigen::Vector3f(0.0f, -1.0f, 0.0f);  // height axis used
  Cloud::Ptr objects;                      // points after ground removal (clusters index it)
  Cloud::Ptr ground;                       // the removed ground points
  // The frame's finite points before the voxel grid (in the grown ROI for crop_first): the trunk
  // is measured on them, at the camera's full resolution.
  Cloud::ConstPtr raw;
  std::vector<TreeCluster> clusters;
  // Cloud after each stage ("voxel", "roi", "outliers", "mls"), when asked for.
  std::map<std::string, Cloud::ConstPtr> stage_clouds;
  // What the frame made the pipeline do that a user should know (points beyond range_max, a
  // voxel grid too large to build): each one line.
  std::vector<std::string> warnings;

  std::size_t accepted() const;
};

class Pipeline {
 public:
  // Throws ConfigError if the configuration is invalid.
  explicit Pipeline(const Config& config);
  const Config& config() const { return config_; }

  // Runs every stage. keep_stage_clouds: fill Result::stage_clouds (debug output).
  Result process(const Cloud& input, const FrameInfo& frame = FrameInfo(), bool keep_stage_clouds = false) const;

 private:
  Config config_;
};

// The ROI of a configuration as planes: a point p is inside when n.p + d >= 0 for every plane;
// its distance to the boundary is the smallest n.p + d (unit normals).
struct Roi {
  std::vector<Eigen::Vector4f> planes;
  // Frustum: |x| <= z tan_x + off_x, |y| <= z tan_y + off_y, z_min <= z <= z_max (the same set as
  // the planes, tested with fewer operations; off_* are 0 unless grown).
  bool frustum = false;
  float tan_x = 0.0f, tan_y = 0.0f, off_x = 0.0f, off_y = 0.0f, z_min = 0.0f, z_max = 0.0f;
  bool contains(const Point& p) const {
    if (frustum)
      return p.z >= z_min && p.z <= z_max && std::fabs(p.x) <= p.z * tan_x + off_x &&
             std::fabs(p.y) <= p.z * tan_y + off_y;
    return containsPlanes(p);
  }
  bool containsPlanes(const Point& p) const;
  float boundaryDistance(const Eigen::Vector3f& p) const;
  // Every plane moved outwards by `margin` (m).
  Roi grown(float margin) const;
};
Roi makeRoi(const RoiConfig& config);

// World up in the optical frame of a camera pitched down by pitch_deg (roll 0).
Eigen::Vector3f upFromPitch(double pitch_deg);

}  // namespace orchard_pcp
