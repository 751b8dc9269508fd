// orchard_pcp/PcpNodelet: the paper's point cloud pipeline (sec. 6) on a PointCloud2 or on a
// depth image + camera_info, publishing orchard_msgs/TreeDetectionArray, markers and, on request,
// the cloud after each stage. A thin wrapper: parameters -> orchard_pcp::Config, messages ->
// pcl cloud (conversions.h), Pipeline::process, results -> messages. Never crashes on input:
// a malformed message is dropped with a throttled error and counted.
#include <nodelet/nodelet.h>
#include <orchard_plumbing/rotation.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/UInt64.h>
#include <tf2/exceptions.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>

#include "orchard_pcp/config.h"
#include "orchard_pcp/isa.h"
#include "orchard_pcp/pipeline.h"
#include "orchard_pcp/ros/conversions.h"
#include "orchard_pcp/ros/ros_params.h"

namespace orchard_pcp {

class PcpNodelet : public nodelet::Nodelet {
 public:
  PcpNodelet() = default;

 private:
  void onInit() override;
  void cloudCallback(const sensor_msgs::PointCloud2ConstPtr& msg);
  void depthCallback(const sensor_msgs::ImageConstPtr& msg);
  void infoCallback(const sensor_msgs::CameraInfoConstPtr& msg);
  void process(const Cloud& cloud, const std_msgs::Header& header, double convert_ms);
  bool lookup(const std_msgs::Header& header, Eigen::Isometry3d& T_map_cloud);
  void drop(const std::string& why);

  NodeOptions opt_;
  std::unique_ptr<Pipeline> pipeline_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Subscriber cloud_sub_, depth_sub_, info_sub_;
  ros::Publisher detections_pub_, detections_map_pub_, markers_pub_, dropped_pub_;
  std::map<std::string, ros::Publisher> debug_pubs_;
  ros::Publisher objects_pub_, ground_pub_, clusters_pub_;
  std::mutex info_mutex_;
  sensor_msgs::CameraInfoConstPtr info_;
  std::mutex process_mutex_;  // one frame at a time; guards buffer_
  Cloud buffer_;              // reused from frame to frame (no fresh pages for a 1280x720 cloud)
  std::atomic<std::uint64_t> received_{0}, processed_{0}, dropped_{0};
};

void PcpNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  Config config;
  try {
    readParameters(pnh, config, opt_);
  } catch (const ConfigError& e) {
    NODELET_FATAL("[pcp::onInit] bad parameter %s/%s - the nodelet stays idle", pnh.getNamespace().c_str(),
                  e.what());
    return;
  }
  pipeline_.reset(new Pipeline(config));
  NODELET_INFO("[pcp::onInit] input %s, map frame '%s'; fast stages' kernels: %s; configuration:\n%s",
               opt_.input.c_str(), opt_.map_frame.c_str(), isaChoice().c_str(), describe(config).c_str());

  if (opt_.publish_map_detections || config.height.axis == HeightAxis::kGravity) {
    tf_buffer_.reset(new tf2_ros::Buffer(ros::Duration(10.0)));
    tf_listener_.reset(new tf2_ros::TransformListener(*tf_buffer_, nh));
  }
  detections_pub_ = nh.advertise<orchard_msgs::TreeDetectionArray>("detections", 10);
  if (opt_.publish_map_detections)
    detections_map_pub_ = nh.advertise<orchard_msgs::TreeDetectionArray>("detections_map", 10);
  markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>("markers", 2);
  dropped_pub_ = pnh.advertise<std_msgs::UInt64>("dropped", 1, true);
  for (const char* stage : {"voxel", "roi", "outliers", "mls"})
    debug_pubs_[stage] = pnh.advertise<sensor_msgs::PointCloud2>(std::string("debug/") + stage, 1);
  objects_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("debug/objects", 1);
  ground_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("debug/ground", 1);
  clusters_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("debug/clusters", 1);
  std_msgs::UInt64 zero;
  dropped_pub_.publish(zero);

  if (opt_.input == "depth") {
    info_sub_ = nh.subscribe("camera_info", 1, &PcpNodelet::infoCallback, this);
    depth_sub_ = nh.subscribe("depth", opt_.queue_size, &PcpNodelet::depthCallback, this);
  } else {
    cloud_sub_ = nh.subscribe("points", opt_.queue_size, &PcpNodelet::cloudCallback, this);
  }
}

void PcpNodelet::drop(const std::string& why) {
  const std::uint64_t n = ++dropped_;
  NODELET_ERROR_THROTTLE(1.0, "[pcp::drop] input dropped: %s (%lu dropped so far)", why.c_str(),
                         static_cast<unsigned long>(n));
  std_msgs::UInt64 m;
  m.data = n;
  dropped_pub_.publish(m);
}

void PcpNodelet::cloudCallback(const sensor_msgs::PointCloud2ConstPtr& msg) {
  ++received_;
  std::lock_guard<std::mutex> lock(process_mutex_);
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  try {
    if (!conversions::toCloud(*msg, buffer_, why)) return drop(why);
  } catch (const std::exception& e) {
    return drop(std::string("conversion failed: ") + e.what());
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  process(buffer_, msg->header, ms);
}

void PcpNodelet::infoCallback(const sensor_msgs::CameraInfoConstPtr& msg) {
  std::lock_guard<std::mutex> lock(info_mutex_);
  info_ = msg;
}

void PcpNodelet::depthCallback(const sensor_msgs::ImageConstPtr& msg) {
  ++received_;
  sensor_msgs::CameraInfoConstPtr info;
  {
    std::lock_guard<std::mutex> lock(info_mutex_);
    info = info_;
  }
  if (!info) return drop("no camera_info received yet");
  std::lock_guard<std::mutex> lock(process_mutex_);
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  try {
    if (!conversions::depthToCloud(*msg, *info, opt_.depth_scale, opt_.depth_min, opt_.depth_max, buffer_, why))
      return drop(why);
  } catch (const std::exception& e) {
    return drop(std::string("depth conversion failed: ") + e.what());
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  process(buffer_, msg->header, ms);
}

bool PcpNodelet::lookup(const std_msgs::Header& header, Eigen::Isometry3d& T) {
  if (!tf_buffer_) return false;
  geometry_msgs::TransformStamped ts;
  // Wait in wall time: tf2's own timeout sleeps in ROS time, which stands still while a stepped bag
  // (orchard_bringup playback) waits for this very answer.
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(opt_.tf_timeout);
  while (!tf_buffer_->canTransform(opt_.map_frame, header.frame_id, header.stamp) && ros::WallTime::now() < deadline)
    ros::WallDuration(0.002).sleep();
  try {
    ts = tf_buffer_->lookupTransform(opt_.map_frame, header.frame_id, header.stamp);
  } catch (const tf2::LookupException& e) {
    NODELET_WARN_THROTTLE(5.0, "[pcp::lookup] no transform %s <- %s: %s", opt_.map_frame.c_str(),
                          header.frame_id.c_str(), e.what());
    return false;
  } catch (const tf2::ConnectivityException& e) {
    NODELET_WARN_THROTTLE(5.0, "[pcp::lookup] frames not connected: %s", e.what());
    return false;
  } catch (const tf2::ExtrapolationException& e) {
    NODELET_WARN_THROTTLE(5.0, "[pcp::lookup] transform not available at the cloud's stamp: %s", e.what());
    return false;
  } catch (const tf2::InvalidArgumentException& e) {
    NODELET_WARN_THROTTLE(5.0, "[pcp::lookup] invalid frame: %s", e.what());
    return false;
  } catch (const tf2::TimeoutException& e) {
    NODELET_WARN_THROTTLE(5.0, "[pcp::lookup] transform timed out: %s", e.what());
    return false;
  } catch (const tf2::TransformException& e) {
    NODELET_WARN_THROTTLE(5.0, "[pcp::lookup] %s", e.what());
    return false;
  }
  const auto& t = ts.transform.translation;
  tf2::Matrix3x3 R;
  std::string why;
  if (!orchard_plumbing::rotationMatrix(ts.transform.rotation, &R, &why)) {
    NODELET_WARN_THROTTLE(5.0, "[pcp::lookup] transform %s <- %s refused: %s", opt_.map_frame.c_str(),
                          header.frame_id.c_str(), why.c_str());
    return false;
  }
  T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) T.linear()(i, j) = R[i][j];
  T.translation() = Eigen::Vector3d(t.x, t.y, t.z);
  return true;
}

// Called with process_mutex_ held.
void PcpNodelet::process(const Cloud& cloud, const std_msgs::Header& header, double convert_ms) {
  if (!pipeline_) return;
  const auto t0 = std::chrono::steady_clock::now();
  Eigen::Isometry3d T_map_cloud = Eigen::Isometry3d::Identity();
  const bool have_tf = lookup(header, T_map_cloud);
  FrameInfo frame;
  if (have_tf && opt_.gravity_from_tf) {
    frame.has_up = true;
    frame.up = (T_map_cloud.linear().transpose() * Eigen::Vector3d::UnitZ()).cast<float>();
  }
  bool want_stages = opt_.debug_clouds;
  for (const auto& kv : debug_pubs_) want_stages = want_stages || kv.second.getNumSubscribers() > 0;
  Result result;
  try {
    result = pipeline_->process(cloud, frame, want_stages);
  } catch (const std::exception& e) {
    return drop(std::string("pipeline failed: ") + e.what());
  }
  ++processed_;
  const double seconds =
      (convert_ms + std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count()) / 1000.0;
  detections_pub_.publish(conversions::toDetections(result, header, seconds, nullptr, opt_.publish_trunk_views));
  if (have_tf && detections_map_pub_) {
    std_msgs::Header mh = header;
    mh.frame_id = opt_.map_frame;
    detections_map_pub_.publish(conversions::toDetections(result, mh, seconds, &T_map_cloud, opt_.publish_trunk_views));
  }
  const std::size_t min_points = static_cast<std::size_t>(pipeline_->config().checks.min_points);
  if (markers_pub_.getNumSubscribers() > 0)
    markers_pub_.publish(conversions::toMarkers(result, header, min_points, opt_.marker_lifetime));
  for (const auto& kv : result.stage_clouds) {
    auto it = debug_pubs_.find(kv.first);
    if (it == debug_pubs_.end() || (!opt_.debug_clouds && it->second.getNumSubscribers() == 0)) continue;
    sensor_msgs::PointCloud2 m;
    conversions::toMsg(*kv.second, header, m);
    it->second.publish(m);
  }
  auto publish = [&](ros::Publisher& pub, const Cloud& c) {
    if (!opt_.debug_clouds && pub.getNumSubscribers() == 0) return;
    sensor_msgs::PointCloud2 m;
    conversions::toMsg(c, header, m);
    pub.publish(m);
  };
  if (result.objects) publish(objects_pub_, *result.objects);
  if (result.ground) publish(ground_pub_, *result.ground);
  if (opt_.debug_clouds || clusters_pub_.getNumSubscribers() > 0) {
    sensor_msgs::PointCloud2 m;
    conversions::clustersToMsg(result, header, min_points, m);
    clusters_pub_.publish(m);
  }
  for (const std::string& w : result.warnings)   // the frame's own warnings (range gate, voxel bound)
    NODELET_WARN_THROTTLE(5.0, "[pcp::process] %s", w.c_str());
  NODELET_DEBUG_THROTTLE(5.0, "[pcp::process] %zu points, %zu trees, %.1f ms (%lu received, %lu processed, %lu dropped)",
                         cloud.size(), result.accepted(), 1000.0 * seconds,
                         static_cast<unsigned long>(received_.load()), static_cast<unsigned long>(processed_.load()),
                         static_cast<unsigned long>(dropped_.load()));
}

}  // namespace orchard_pcp

PLUGINLIB_EXPORT_CLASS(orchard_pcp::PcpNodelet, nodelet::Nodelet)
