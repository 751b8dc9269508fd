// tree_localisation_node: trees and rows from the map's occupied voxel centres (paper section 4.3),
// the data-collection waypoints (figure 5) and the lane-pass waypoints. A shell around the core
// (tree_localisation.h): it converts messages and reads parameters.
//
// Subscribed: octomap_point_cloud_centers (sensor_msgs/PointCloud2, x y z)
// Published (latched): trees/map (orchard_msgs/TreeArray), trees/collection_waypoints and
//   trees/lane_waypoints (geometry_msgs/PoseArray), trees/markers (visualization_msgs/MarkerArray)
// Service: ~localise_trees (orchard_msgs/LocaliseTrees)
// Parameters are re-read at every localisation, so a caller may change them between calls.
#include <cmath>
#include <mutex>
#include <set>
#include <sstream>

#include <geometry_msgs/PoseArray.h>
#include <orchard_msgs/LocaliseTrees.h>
#include <orchard_msgs/TreeArray.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <visualization_msgs/MarkerArray.h>

#include <orchard_plumbing/node_help.h>
#include <orchard_plumbing/params.h>
#include <orchard_plumbing/rotation.h>

#include "orchard_mapping/cloud_conversion.h"
#include "orchard_mapping/ros_params.h"
#include "orchard_mapping/tree_localisation.h"

namespace orchard_mapping
{
class TreeLocalisationNode
{
public:
  TreeLocalisationNode(ros::NodeHandle nh, ros::NodeHandle pnh) : nh_(nh), pnh_(pnh)
  {
    std::string error;
    try
    {
      const orchard_plumbing::ParamReader in(pnh_);
      in.read("frame_id", &frame_id_);
      in.read("resolution", &resolution_, 0.001, 10.0);
      in.read("update_period", &update_period_, 0.0);
      startup_keys_ = in.knownKeys();
    }
    catch (const orchard_plumbing::ParamError& e)
    {
      error = e.what();
    }
    if (error.empty())
      error = readConfigs();
    if (!error.empty())
    {
      ROS_FATAL("[orchard_mapping::TreeLocalisationNode] bad parameter %s/%s", pnh_.getNamespace().c_str(),
                error.c_str());
      throw std::invalid_argument(error);
    }
    trees_pub_ = nh_.advertise<orchard_msgs::TreeArray>("trees/map", 1, true);
    collection_pub_ = nh_.advertise<geometry_msgs::PoseArray>("trees/collection_waypoints", 1, true);
    lane_pub_ = nh_.advertise<geometry_msgs::PoseArray>("trees/lane_waypoints", 1, true);
    markers_pub_ = nh_.advertise<visualization_msgs::MarkerArray>("trees/markers", 1, true);
    centers_sub_ = nh_.subscribe("octomap_point_cloud_centers", 1, &TreeLocalisationNode::centersCallback, this);
    service_ = pnh_.advertiseService("localise_trees", &TreeLocalisationNode::serve, this);
    if (update_period_ > 0.0)
      timer_ = nh_.createTimer(ros::Duration(update_period_), &TreeLocalisationNode::timer, this);
    ROS_INFO("[orchard_mapping::TreeLocalisationNode] resolution %.3f m, centre_method %s, ground %.2f + %.2f m, "
             "cluster tolerance %.2f m, row tolerance %.2f m, update_period %.1f s",
             resolution_, loc_config_.centre_method.c_str(), loc_config_.ground_z, loc_config_.ground_threshold,
             loc_config_.cluster_tolerance, loc_config_.row_tolerance, update_period_);
  }

private:
  // Every key but the startup ones, re-read at each localisation; an unknown key is refused.
  std::string readConfigs()
  {
    try
    {
      const orchard_plumbing::ParamReader in(pnh_);
      for (const std::string& key : startup_keys_)
        in.allow(key);
      loc_config_ = readLocalisationConfig(in);
      collection_config_ = readCollectionConfig(in.scope("collection"));
      lane_config_ = readLanePassConfig(in.scope("lane_pass"));
      in.refuseUnknown();
    }
    catch (const orchard_plumbing::ParamError& e)
    {
      return e.what();
    }
    collection_config_.ground_z = loc_config_.ground_z;
    lane_config_.ground_z = loc_config_.ground_z;
    std::string e = loc_config_.validate();
    if (e.empty())
      e = collection_config_.validate();
    if (!e.empty())
      return e;
    e = lane_config_.validate();
    return e.empty() ? "" : "lane_pass/" + e;
  }

  void centersCallback(const sensor_msgs::PointCloud2::ConstPtr& cloud)
  {
    if (cloud->header.frame_id != frame_id_)
    {
      ROS_ERROR_THROTTLE(5.0, "[orchard_mapping::TreeLocalisationNode::centersCallback] centres in frame '%s', "
                              "expected '%s': skipped", cloud->header.frame_id.c_str(), frame_id_.c_str());
      return;
    }
    std::vector<float> xyz;
    CloudStats stats;
    const std::string why = cloudToMap(*cloud, RigidTransform(), CloudFilter(), &xyz, &stats);
    if (!why.empty() && stats.points > 0)
    {
      ROS_ERROR_THROTTLE(5.0, "[orchard_mapping::TreeLocalisationNode::centersCallback] malformed centres cloud "
                              "skipped: %s", why.c_str());
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    centers_.resize(xyz.size() / 3);
    for (std::size_t i = 0; i < centers_.size(); ++i)
      centers_[i] = Point3{ xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2] };
    stamp_ = cloud->header.stamp;
    received_ = true;
    fresh_ = true;
  }

  void timer(const ros::TimerEvent&)
  {
    if (!fresh_)
      return;
    std::string message;
    localise(&message, nullptr);
  }

  bool serve(orchard_msgs::LocaliseTrees::Request&, orchard_msgs::LocaliseTrees::Response& res)
  {
    res.success = localise(&res.message, &res);
    return true;
  }

  // Runs the core on the latest centres, publishes, and fills res when given.
  bool localise(std::string* message, orchard_msgs::LocaliseTrees::Response* res)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    fresh_ = false;
    if (!received_)
    {
      *message = "no octomap_point_cloud_centers received yet";
      return false;
    }
    std::string error = readConfigs();
    Localisation loc;
    if (error.empty())
      error = localiseTrees(centers_, resolution_, loc_config_, &loc);
    std::vector<CollectionWaypoint> collection;
    if (error.empty())
      error = collectionWaypoints(loc, collection_config_, &collection);
    std::vector<Pose4> lane;
    if (error.empty() && !loc.rows.empty())
      error = lanePassWaypoints(loc, lane_config_, &lane);
    if (!error.empty())
    {
      *message = error;
      ROS_WARN("[orchard_mapping::TreeLocalisationNode::localise] %s", error.c_str());
      return false;
    }

    std_msgs::Header header;
    header.frame_id = frame_id_;
    header.stamp = stamp_;
    orchard_msgs::TreeArray trees;
    trees.header = header;
    std::size_t stems = 0;
    for (const MapTree& t : loc.trees)
    {
      orchard_msgs::Tree m;
      m.id = t.id;
      m.row = t.row;
      m.position.x = t.x;
      m.position.y = t.y;
      m.position.z = loc_config_.ground_z;
      m.height = t.height;
      m.trunk_diameter = std::numeric_limits<double>::quiet_NaN();
      m.crown_width = t.crown_width;
      m.n_views = 0;
      m.height_sigma = std::numeric_limits<double>::quiet_NaN();
      trees.trees.push_back(m);
      stems += t.has_stem ? 1 : 0;
    }
    geometry_msgs::PoseArray collection_msg, lane_msg;
    collection_msg.header = lane_msg.header = header;
    std::size_t not_fitting = 0;
    for (const CollectionWaypoint& w : collection)
    {
      collection_msg.poses.push_back(toPose(w.pose));
      not_fitting += w.fits ? 0 : 1;
    }
    for (const Pose4& p : lane)
      lane_msg.poses.push_back(toPose(p));
    trees_pub_.publish(trees);
    collection_pub_.publish(collection_msg);
    lane_pub_.publish(lane_msg);
    markers_pub_.publish(markers(loc, header));

    std::ostringstream s;
    s << loc.trees.size() << " trees in " << loc.rows.size() << " rows (direction "
      << loc.row_direction * 180.0 / M_PI << " deg) from " << loc.input_voxels << " voxels; " << loc.clusters
      << " clusters, " << loc.rejected_clusters << " rejected, " << loc.split_clusters << " split; centres by "
      << loc_config_.centre_method << ", " << stems << " with a mapped stem; " << collection.size()
      << " collection waypoints (" << not_fitting << " cannot hold the whole tree)";
    *message = s.str();
    ROS_INFO("[orchard_mapping::TreeLocalisationNode::localise] %s", message->c_str());
    if (res)
    {
      res->trees = trees;
      res->collection_waypoints = collection_msg;
    }
    return true;
  }

  static geometry_msgs::Pose toPose(const Pose4& p)
  {
    geometry_msgs::Pose pose;
    pose.position.x = p.x;
    pose.position.y = p.y;
    pose.position.z = p.z;
    pose.orientation = orchard_plumbing::quaternionFromYaw(p.yaw);
    return pose;
  }

  visualization_msgs::MarkerArray markers(const Localisation& loc, const std_msgs::Header& header) const
  {
    visualization_msgs::MarkerArray out;
    visualization_msgs::Marker clear;
    clear.action = visualization_msgs::Marker::DELETEALL;
    out.markers.push_back(clear);
    int id = 0;
    for (const MapTree& t : loc.trees)
    {
      visualization_msgs::Marker m;
      m.header = header;
      m.ns = "trees";
      m.id = id++;
      m.type = visualization_msgs::Marker::CYLINDER;
      m.pose.position.x = t.x;
      m.pose.position.y = t.y;
      m.pose.position.z = loc_config_.ground_z + 0.5 * t.height;
      m.pose.orientation.w = 1.0;
      m.scale.x = m.scale.y = std::max(0.05, t.crown_width);
      m.scale.z = std::max(0.05, t.height);
      m.color.g = 0.8f;
      m.color.a = 0.3f;
      out.markers.push_back(m);
      visualization_msgs::Marker label = m;
      label.ns = "labels";
      label.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
      label.pose.position.z = loc_config_.ground_z + t.height + 0.2;
      label.scale.x = label.scale.y = 0.0;
      label.scale.z = 0.25;
      label.color.r = label.color.g = label.color.b = label.color.a = 1.0f;
      label.text = std::to_string(t.id) + " r" + std::to_string(t.row);
      out.markers.push_back(label);
    }
    const double ca = std::cos(loc.row_direction), sa = std::sin(loc.row_direction);
    for (const TreeRow& row : loc.rows)
    {
      visualization_msgs::Marker m;
      m.header = header;
      m.ns = "rows";
      m.id = row.id;
      m.type = visualization_msgs::Marker::LINE_STRIP;
      m.pose.orientation.w = 1.0;
      m.scale.x = 0.05;
      m.color.b = 1.0f;
      m.color.a = 1.0f;
      for (double s : { row.along_min, row.along_max })
      {
        geometry_msgs::Point p;
        p.x = s * ca - row.across * sa;
        p.y = s * sa + row.across * ca;
        p.z = loc_config_.ground_z + 0.05;
        m.points.push_back(p);
      }
      out.markers.push_back(m);
    }
    return out;
  }

  ros::NodeHandle nh_, pnh_;
  std::set<std::string> startup_keys_;  // read once, in the constructor
  std::string frame_id_ = "map";
  double resolution_ = 0.05;
  double update_period_ = 0.0;
  LocalisationConfig loc_config_;
  CollectionConfig collection_config_;
  LanePassConfig lane_config_;
  ros::Publisher trees_pub_, collection_pub_, lane_pub_, markers_pub_;
  ros::Subscriber centers_sub_;
  ros::ServiceServer service_;
  ros::Timer timer_;
  std::mutex mutex_;
  std::vector<Point3> centers_;
  ros::Time stamp_;
  bool received_ = false, fresh_ = false;
};
}  // namespace orchard_mapping

int main(int argc, char** argv)
{
  if (orchard_plumbing::printHelp(argc, argv, "tree_localisation_node",
                                 "Trees, rows and data-collection waypoints from the OctoMap (the paper's sec.\n"
                                 "4.3): service ~localise_trees, topics /trees/map, trees/lane_waypoints.\n"
                                 "Parameters: config/tree_localisation.yaml."))
    return 0;
  ros::init(argc, argv, "tree_localisation");
  try
  {
    orchard_mapping::TreeLocalisationNode node(ros::NodeHandle(), ros::NodeHandle("~"));
    ros::spin();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("[tree_localisation] %s", e.what());
    return 1;
  }
  return 0;
}
