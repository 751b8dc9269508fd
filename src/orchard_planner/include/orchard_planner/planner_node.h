// The ROS wrapper of the planner (paper section 4.4, MoveIt replaced by OMPL): one class taking
// (nh, private_nh) that converts messages and parameters and calls the core (planner.h).
#pragma once

#include <deque>
#include <memory>
#include <string>

#include <nav_msgs/Path.h>
#include <ros/ros.h>

#include <orchard_msgs/Octomap.h>
#include <orchard_msgs/PlanPath.h>

#include "orchard_planner/map_refresh.h"
#include "orchard_planner/planner.h"

namespace orchard_planner
{
/// The core's path as a nav_msgs/Path in `frame_id` (orientation = yaw about z).
nav_msgs::Path toPathMsg(const std::vector<Pose>& path, const std::string& frame_id, const ros::Time& stamp);
/// Position and yaw of a pose message (the orientation's heading through tf2; an all-zero, unset
/// orientation means yaw 0). Throws std::invalid_argument for a non-finite or near-zero quaternion.
Pose fromPoseMsg(const geometry_msgs::Pose& pose);

class PlannerNode
{
public:
  /// Throws std::runtime_error when the parameters are invalid or map_file cannot be loaded.
  PlannerNode(ros::NodeHandle nh, ros::NodeHandle private_nh);

private:
  void mapCallback(const orchard_msgs::Octomap::ConstPtr& msg);
  bool planPath(orchard_msgs::PlanPath::Request& req, orchard_msgs::PlanPath::Response& res);
  /// Reads a newer map when the refresh policy says one is due (always while there is none):
  /// fetches the latched topic (map_on_request), reads the newest pending message and rebuilds
  /// the planner's distance map. False (and *why) when no map can be used.
  bool refreshMap(std::string* why);
  /// With map_on_request: subscribes to the latched map topic until a message comes or map_wait.
  void fetchMap();
  /// Gives pending_ to the planner; a map it refuses leaves the previous one in use.
  void adoptPending();
  /// The newest pending message that reads as a map (malformed ones are logged and dropped);
  /// nullptr, and *unchanged = true, when it holds the same bytes as the map in use.
  std::unique_ptr<octomap::OcTree> takePendingMessage(bool* unchanged);

  ros::NodeHandle nh_, pnh_;
  std::string frame_id_;
  bool map_on_request_ = true;  // subscribe to octomap_binary only while a request reads it
  double map_wait_ = 2.0;       // s of wall time a request waits for the map
  std::unique_ptr<Planner> planner_;
  std::unique_ptr<octomap::OcTree> pending_;  // map_file, not yet given to the planner
  std::deque<orchard_msgs::Octomap::ConstPtr> pending_msgs_;  // the newest messages, read at the next request
  orchard_msgs::Octomap::ConstPtr adopted_msg_;                // the message of the map in use
  MapRefreshPolicy refresh_;  // when a newer map is read (min_rebuild_interval, map_refresh_share)
  std::string last_map_error_;  // why the last map was refused
  bool has_map_ = false;
  std::size_t maps_received_ = 0, maps_rejected_ = 0, maps_unchanged_ = 0;
  ros::Subscriber map_sub_;
  ros::ServiceServer plan_srv_;
  ros::Publisher path_pub_;
};

}  // namespace orchard_planner
