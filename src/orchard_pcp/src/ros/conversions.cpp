#include "orchard_pcp/ros/conversions.h"

#include <image_geometry/pinhole_camera_model.h>
#include <orchard_plumbing/cloud_check.h>
#include <orchard_plumbing/depth_to_points.h>
#include <sensor_msgs/PointField.h>

#include <cmath>
#include <cstring>
#include <limits>

namespace orchard_pcp {
namespace conversions {
namespace {

bool hostIsBigEndian() {
  const std::uint16_t one = 1;
  return *reinterpret_cast<const std::uint8_t*>(&one) == 0;
}

}  // namespace

bool toCloud(const sensor_msgs::PointCloud2& msg, Cloud& out, std::string& reason) {
  orchard_plumbing::XyzLayout layout;
  reason = orchard_plumbing::checkCloud(msg, &layout);
  if (!reason.empty()) return false;
  const std::uint64_t n = static_cast<std::uint64_t>(msg.width) * msg.height;
  if (n > kMaxPoints) {
    reason = "too many points (" + std::to_string(n) + ")";
    return false;
  }
  const orchard_plumbing::XyzField* ref = layout.field;
  out.header.frame_id = msg.header.frame_id;
  out.header.stamp = msg.header.stamp.toNSec() / 1000ULL;
  out.width = msg.width;
  out.height = msg.height;
  out.is_dense = false;
  out.points.resize(static_cast<std::size_t>(msg.width) * msg.height);
  const bool packed = layout.packedFloat32();
  std::size_t valid = 0;
  const std::uint8_t* data = msg.data.data();
  auto read = [&](const std::uint8_t* p, const orchard_plumbing::XyzField& f) -> float {
    if (f.datatype == sensor_msgs::PointField::FLOAT32) {
      float v;
      std::memcpy(&v, p + f.offset, 4);
      return v;
    }
    double v;
    std::memcpy(&v, p + f.offset, 8);
    return static_cast<float>(v);
  };
  for (std::uint32_t r = 0; r < msg.height; ++r) {
    const std::uint8_t* row = data + static_cast<std::size_t>(r) * msg.row_step;
    Point* dst = &out.points[static_cast<std::size_t>(r) * msg.width];
    for (std::uint32_t c = 0; c < msg.width; ++c) {
      const std::uint8_t* p = row + static_cast<std::size_t>(c) * msg.point_step;
      Point& q = dst[c];
      if (packed) {
        std::memcpy(q.data, p + ref[0].offset, 12);
      } else {
        q.x = read(p, ref[0]);
        q.y = read(p, ref[1]);
        q.z = read(p, ref[2]);
      }
      q.data[3] = 1.0f;
      valid += (std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z)) ? 1 : 0;
    }
  }
  if (valid == 0) {
    reason = "no valid point (all NaN or infinite)";
    return false;
  }
  out.is_dense = valid == out.points.size();
  return true;
}

bool depthToCloud(const sensor_msgs::Image& depth, const sensor_msgs::CameraInfo& info, double depth_scale,
                  double min_depth, double max_depth, Cloud& out, std::string& reason) {
  reason = orchard_plumbing::checkDepthImage(depth);
  if (!reason.empty()) return false;
  const std::uint64_t n = static_cast<std::uint64_t>(depth.width) * depth.height;
  if (n > kMaxPoints) {
    reason = "depth image too large";
    return false;
  }
  image_geometry::PinholeCameraModel camera;
  reason = orchard_plumbing::cameraModelFor(depth, info, &camera);
  if (!reason.empty()) return false;
  if (!(depth_scale > 0.0)) {
    reason = "depth_scale must be > 0";
    return false;
  }
  out.header.frame_id = depth.header.frame_id;
  out.header.stamp = depth.header.stamp.toNSec() / 1000ULL;
  out.width = depth.width;
  out.height = depth.height;
  out.points.resize(static_cast<std::size_t>(n));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  orchard_plumbing::DepthWindow window;
  window.scale = depth_scale;
  window.min = min_depth;
  window.max = max_depth;
  Point* dst = out.points.data();
  const std::size_t valid = orchard_plumbing::depthToPoints(
      depth, camera, window,
      [dst](std::size_t i, float x, float y, float z) {
        dst[i].x = x;
        dst[i].y = y;
        dst[i].z = z;
        dst[i].data[3] = 1.0f;
      },
      [dst, nan](std::size_t i) {
        dst[i].x = dst[i].y = dst[i].z = nan;
        dst[i].data[3] = 1.0f;
      });
  if (valid == 0) {
    reason = "no valid depth";
    return false;
  }
  out.is_dense = valid == out.points.size();
  return true;
}

orchard_msgs::TreeDetectionArray toDetections(const Result& result, const std_msgs::Header& header,
                                              double processing_time, const Eigen::Isometry3d* T, bool trunk_views) {
  orchard_msgs::TreeDetectionArray msg;
  msg.header = header;
  msg.processing_time = processing_time;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto finite = [nan](double v) { return std::isfinite(v) ? v : nan; };
  for (const auto& c : result.clusters) {
    const bool stem_only = trunk_views && c.trunk_view;
    if (c.status != ClusterStatus::kAccepted && !stem_only) continue;
    orchard_msgs::TreeDetection d;
    d.method = orchard_msgs::TreeDetection::METHOD_PCP;
    d.confidence = 1.0f;
    Eigen::Vector3d p = c.stem.cast<double>();
    if (T) p = (*T) * p;
    d.position.x = p.x();
    d.position.y = p.y();
    d.position.z = p.z();
    d.height = stem_only ? nan : finite(c.height);
    d.width = stem_only ? nan : finite(c.crown_width);
    d.trunk_diameter = finite(c.trunk_diameter);
    d.distance = finite(c.distance);
    d.point_count = static_cast<std::uint32_t>(c.point_count);
    d.tree_id = -1;
    msg.detections.push_back(d);
  }
  return msg;
}

visualization_msgs::MarkerArray toMarkers(const Result& result, const std_msgs::Header& header,
                                          std::size_t min_points, double lifetime) {
  visualization_msgs::MarkerArray arr;
  visualization_msgs::Marker clear;
  clear.header = header;
  clear.action = visualization_msgs::Marker::DELETEALL;
  arr.markers.push_back(clear);
  int id = 0;
  for (const auto& c : result.clusters) {
    if (c.point_count < min_points) continue;
    const bool ok = c.status == ClusterStatus::kAccepted;
    visualization_msgs::Marker box;
    box.header = header;
    box.ns = ok ? "pcp_trees" : "pcp_rejected";
    box.id = id++;
    box.type = visualization_msgs::Marker::CUBE;
    box.action = visualization_msgs::Marker::ADD;
    const Eigen::Vector3f mid = 0.5f * (c.min + c.max), size = (c.max - c.min).cwiseMax(0.01f);
    box.pose.position.x = mid.x();
    box.pose.position.y = mid.y();
    box.pose.position.z = mid.z();
    box.pose.orientation.w = 1.0;
    box.scale.x = size.x();
    box.scale.y = size.y();
    box.scale.z = size.z();
    box.color.r = ok ? 0.1f : 0.6f;
    box.color.g = ok ? 0.9f : 0.6f;
    box.color.b = ok ? 0.2f : 0.6f;
    box.color.a = ok ? 0.35f : 0.15f;
    box.lifetime = ros::Duration(lifetime);
    arr.markers.push_back(box);
    visualization_msgs::Marker text = box;
    text.id = id++;
    text.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
    text.pose.position.y = c.min.y() - 0.1;  // above the box (optical y points down)
    text.scale.x = text.scale.y = 0.0;
    text.scale.z = 0.12;
    text.color.r = text.color.g = text.color.b = 1.0f;
    text.color.a = 1.0f;
    char buf[96];
    if (ok)
      std::snprintf(buf, sizeof(buf), "%.2f m", c.height);
    else
      std::snprintf(buf, sizeof(buf), "%s", statusName(c.status));
    text.text = buf;
    arr.markers.push_back(text);
  }
  return arr;
}

void toMsg(const Cloud& cloud, const std_msgs::Header& header, sensor_msgs::PointCloud2& msg) {
  msg.header = header;
  msg.height = cloud.height;
  msg.width = cloud.width;
  if (static_cast<std::size_t>(msg.height) * msg.width != cloud.size()) {
    msg.height = 1;
    msg.width = static_cast<std::uint32_t>(cloud.size());
  }
  msg.fields.resize(3);
  const char* names[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    msg.fields[k].name = names[k];
    msg.fields[k].offset = 4 * k;
    msg.fields[k].datatype = sensor_msgs::PointField::FLOAT32;
    msg.fields[k].count = 1;
  }
  msg.is_bigendian = hostIsBigEndian();
  msg.point_step = 12;
  msg.row_step = msg.point_step * msg.width;
  msg.is_dense = cloud.is_dense;
  msg.data.resize(static_cast<std::size_t>(msg.row_step) * msg.height);
  for (std::size_t i = 0; i < cloud.size(); ++i) std::memcpy(&msg.data[12 * i], cloud[i].data, 12);
}

void clustersToMsg(const Result& result, const std_msgs::Header& header, std::size_t min_points,
                   sensor_msgs::PointCloud2& msg) {
  std::size_t n = 0;
  for (const auto& c : result.clusters)
    if (c.point_count >= min_points) n += c.point_count;
  msg.header = header;
  msg.height = 1;
  msg.width = static_cast<std::uint32_t>(n);
  msg.fields.resize(4);
  const char* names[4] = {"x", "y", "z", "rgb"};
  for (int k = 0; k < 4; ++k) {
    msg.fields[k].name = names[k];
    msg.fields[k].offset = 4 * k;
    msg.fields[k].datatype = sensor_msgs::PointField::FLOAT32;
    msg.fields[k].count = 1;
  }
  msg.is_bigendian = hostIsBigEndian();
  msg.point_step = 16;
  msg.row_step = 16 * msg.width;
  msg.is_dense = true;
  msg.data.resize(16 * n);
  static const std::uint32_t palette[6] = {0x33cc33, 0x3399ff, 0xff9933, 0xcc33cc, 0x33cccc, 0xffcc00};
  std::size_t o = 0;
  int accepted = 0;
  for (const auto& c : result.clusters) {
    if (c.point_count < min_points) continue;
    const std::uint32_t rgb = c.status == ClusterStatus::kAccepted ? palette[accepted++ % 6] : 0x808080;
    float packed;
    std::memcpy(&packed, &rgb, 4);
    for (int i : c.indices) {
      std::memcpy(&msg.data[o], (*result.objects)[i].data, 12);
      std::memcpy(&msg.data[o + 12], &packed, 4);
      o += 16;
    }
  }
}

}  // namespace conversions
}  // namespace orchard_pcp
