// The mapping node (paper section 4.2) in the style of octomap_server: one class taking
// (nh, private_nh), shared by the node executable and the nodelet. The occupancy map itself is
// liboctomap's OcTree; clouds go in through ScanInserter (scan_insertion.h).
#pragma once

#include <cstddef>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nav_msgs/OccupancyGrid.h>
#include <octomap/OcTree.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Header.h>
#include <visualization_msgs/MarkerArray.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <orchard_msgs/Octomap.h>
#include <orchard_msgs/ResetMap.h>
#include <orchard_msgs/SaveMap.h>

#include "orchard_mapping/cloud_conversion.h"
#include "orchard_mapping/cloud_tally.h"
#include "orchard_mapping/map_queries.h"
#include "orchard_mapping/scan_insertion.h"

namespace orchard_mapping
{
/// Parameters (octomap_server's names; see config/octomap_server.yaml for types, units, defaults).
struct OctomapServerConfig
{
  std::string frame_id = "map";
  double resolution = 0.05;
  double max_range = 3.0;  // sensor_model/max_range
  double prob_hit = 0.7;   // sensor_model/hit
  double prob_miss = 0.4;  // sensor_model/miss
  double thres_min = 0.12;  // sensor_model/min
  double thres_max = 0.97;  // sensor_model/max
  double pointcloud_min_z = -std::numeric_limits<double>::max();
  double pointcloud_max_z = std::numeric_limits<double>::max();
  double occupancy_min_z = -std::numeric_limits<double>::max();
  double occupancy_max_z = std::numeric_limits<double>::max();
  bool filter_speckles = false;
  bool latch = true;
  bool centers_at_resolution = true;
  double color_factor = 0.8;
  double publish_period = 1.0;  // s; 0 = after every cloud (octomap_server)
  double tf_timeout = 0.2;      // s
  int queue_size = 5;
  std::string map_file;

  std::string validate() const;
};

/// Reads every key of config/octomap_server.yaml under `private_nh` (absent: the struct's value);
/// throws orchard_plumbing::ParamError on a wrong type or an unknown key.
OctomapServerConfig readOctomapServerConfig(const ros::NodeHandle& private_nh);

class OctomapServer
{
public:
  OctomapServer(ros::NodeHandle nh, ros::NodeHandle private_nh);

  /// Counters of what the node did since it started.
  using Counters = CloudCounters;
  const Counters& counters() const { return tally_.counters(); }

private:
  void cloudCallback(const sensor_msgs::PointCloud2::ConstPtr& cloud);
  /// T_map_sensor at the cloud's stamp; false (counted and logged) when tf has none usable.
  bool sensorPose(const sensor_msgs::PointCloud2& cloud, RigidTransform* T_map_sensor);
  /// Counts and logs (throttled) a cloud that was not inserted.
  void reportSkipped(const sensor_msgs::PointCloud2& cloud, CloudOutcome outcome, const std::string& why);
  void publishTimer(const ros::TimerEvent&);
  /// The map's published forms; a latched one no one subscribes to is built when one connects.
  enum MapProduct { kBinary = 0, kCenters, kMarkers, kProjected, kProductCount };
  template <class M>
  ros::Publisher advertiseProduct(const std::string& topic, MapProduct product)
  {
    ros::AdvertiseOptions opts;
    opts.init<M>(topic, 1, [this, product](const ros::SingleSubscriberPublisher&) { onConnect(product); });
    opts.latch = config_.latch;
    return nh_.advertise(opts);
  }
  bool wanted(MapProduct product, const ros::Publisher& pub);
  void onConnect(MapProduct product);
  void publishAll(const ros::Time& stamp);
  void publishProducts(const ros::Time& stamp, const std::vector<MapProduct>& products);
  orchard_msgs::Octomap binaryMessage(const std_msgs::Header& header) const;
  sensor_msgs::PointCloud2 centersMessage(const std_msgs::Header& header, const std::vector<Point3>& centers) const;
  visualization_msgs::MarkerArray markersMessage(const std_msgs::Header& header,
                                                 const std::vector<Point3>& centers) const;
  nav_msgs::OccupancyGrid projectedMessage(const std_msgs::Header& header, const ros::Time& stamp) const;
  bool saveMap(orchard_msgs::SaveMap::Request& req, orchard_msgs::SaveMap::Response& res);
  bool resetMap(orchard_msgs::ResetMap::Request& req, orchard_msgs::ResetMap::Response& res);
  bool clearBbx(orchard_msgs::ResetMap::Request& req, orchard_msgs::ResetMap::Response& res);
  bool loadMap(const std::string& filename, std::string* error);
  void applySensorModel();

  ros::NodeHandle nh_, pnh_;
  OctomapServerConfig config_;
  std::unique_ptr<octomap::OcTree> tree_;
  ScanInserter inserter_;
  std::mutex mutex_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  ros::Subscriber cloud_sub_;
  ros::Publisher binary_pub_, centers_pub_, markers_pub_, projected_pub_;
  ros::ServiceServer save_srv_, reset_srv_, clear_srv_;
  ros::Timer publish_timer_;
  bool map_changed_ = true;
  ros::Time products_stamp_;  // the stamp of the map's last publication
  bool stale_[kProductCount] = {false, false, false, false};  // latched, changed, not yet sent
  CloudFilter cloud_filter_;  // pointcloud_min_z / max_z
  std::vector<float> xyz_;     // converted points of a cloud not readable in place
  CloudTally tally_;
};

}  // namespace orchard_mapping
