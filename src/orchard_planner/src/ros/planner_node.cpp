#include "orchard_planner/planner_node.h"

#include <cmath>
#include <stdexcept>

#include <orchard_plumbing/latched_fetch.h>
#include <orchard_plumbing/octree_io.h>
#include <orchard_plumbing/params.h>
#include <orchard_plumbing/rotation.h>

#include "orchard_planner/ros_params.h"

namespace orchard_planner
{
nav_msgs::Path toPathMsg(const std::vector<Pose>& path, const std::string& frame_id, const ros::Time& stamp)
{
  nav_msgs::Path msg;
  msg.header.frame_id = frame_id;
  msg.header.stamp = stamp;
  msg.poses.reserve(path.size());
  for (const Pose& p : path)
  {
    geometry_msgs::PoseStamped ps;
    ps.header = msg.header;
    ps.pose.position.x = p.x;
    ps.pose.position.y = p.y;
    ps.pose.position.z = p.z;
    ps.pose.orientation = orchard_plumbing::quaternionFromYaw(p.yaw);
    msg.poses.push_back(ps);
  }
  return msg;
}

Pose fromPoseMsg(const geometry_msgs::Pose& pose)
{
  const geometry_msgs::Quaternion& q = pose.orientation;
  Pose p;
  p.x = pose.position.x;
  p.y = pose.position.y;
  p.z = pose.position.z;
  p.yaw = 0.0;
  if (orchard_plumbing::isZeroQuaternion(q))
    return p;  // an unset orientation: heading 0
  std::string why;
  if (!orchard_plumbing::yawOf(q, &p.yaw, &why))
    throw std::invalid_argument("orientation: " + why);
  return p;
}

PlannerNode::PlannerNode(ros::NodeHandle nh, ros::NodeHandle private_nh) : nh_(nh), pnh_(private_nh)
{
  PlannerConfig config;
  std::string map_file;
  frame_id_ = "map";
  double min_rebuild_interval = 0.0, map_refresh_share = 0.1;
  try
  {
    const orchard_plumbing::ParamReader in(pnh_);
    config = readPlannerConfig(in);
    in.read("frame_id", &frame_id_);
    in.read("min_rebuild_interval", &min_rebuild_interval, 0.0);
    in.read("map_refresh_share", &map_refresh_share, 0.01, 1.0);
    in.read("map_file", &map_file);
    in.read("map_on_request", &map_on_request_);
    in.read("map_wait", &map_wait_, 0.0, 60.0);
    in.refuseUnknown();
  }
  catch (const orchard_plumbing::ParamError& e)
  {
    ROS_FATAL("[orchard_planner::PlannerNode] invalid parameter %s/%s", pnh_.getNamespace().c_str(), e.what());
    throw std::runtime_error(e.what());
  }
  const std::string error = config.validate();
  if (!error.empty())
  {
    ROS_FATAL("[orchard_planner::PlannerNode] invalid parameter: %s", error.c_str());
    throw std::runtime_error(error);
  }
  planner_.reset(new Planner(config));
  refresh_ = MapRefreshPolicy(min_rebuild_interval, map_refresh_share);
  if (!map_file.empty())
  {
    std::string why;
    pending_ = orchard_plumbing::loadMapFile(map_file, &why);
    if (!pending_)
    {
      ROS_FATAL("[orchard_planner::PlannerNode] cannot load map_file '%s': %s", map_file.c_str(), why.c_str());
      throw std::runtime_error(why);
    }
    if (!refreshMap(&why))
    {
      ROS_FATAL("[orchard_planner::PlannerNode] map_file '%s' unusable: %s", map_file.c_str(), why.c_str());
      throw std::runtime_error(why);
    }
  }

  path_pub_ = nh_.advertise<nav_msgs::Path>("planned_path", 1, true);
  // Why on request by default: a subscription kept open makes the mapper serialise the whole
  // octree on every update (seconds per update on a large orchard) for maps no one reads.
  if (!map_on_request_)
    map_sub_ = nh_.subscribe("octomap_binary", 1, &PlannerNode::mapCallback, this);
  plan_srv_ = nh_.advertiseService("plan_path", &PlannerNode::planPath, this);
  ROS_INFO("[orchard_planner::PlannerNode] %s; frame_id %s, %s, map %s, map topic %s (%s), service %s",
           planner_->config().describe().c_str(), frame_id_.c_str(), refresh_.describe().c_str(),
           map_file.empty() ? "(from topic)" : map_file.c_str(), nh_.resolveName("octomap_binary").c_str(),
           map_on_request_ ? "read at each request" : "subscribed", plan_srv_.getService().c_str());
}

void PlannerNode::mapCallback(const orchard_msgs::Octomap::ConstPtr& msg)
{
  if (!msg->header.frame_id.empty() && msg->header.frame_id != frame_id_)
  {
    ++maps_rejected_;
    ROS_WARN_THROTTLE(5.0, "[orchard_planner::PlannerNode::mapCallback] ignoring a map in frame '%s' (expected '%s')",
                      msg->header.frame_id.c_str(), frame_id_.c_str());
    return;
  }
  // Nothing is read here: the newest messages wait for the next request, so a mapping node
  // publishing every second costs nothing until a path is asked for. Two are kept so that a
  // malformed newest message does not hide a good one before it.
  ++maps_received_;
  pending_msgs_.push_back(msg);
  while (pending_msgs_.size() > 2)
    pending_msgs_.pop_front();
  ROS_DEBUG_THROTTLE(5.0, "[orchard_planner::PlannerNode::mapCallback] %zu maps received", maps_received_);
}

std::unique_ptr<octomap::OcTree> PlannerNode::takePendingMessage(bool* unchanged)
{
  *unchanged = false;
  while (!pending_msgs_.empty())
  {
    const orchard_msgs::Octomap::ConstPtr msg = pending_msgs_.back();
    pending_msgs_.pop_back();
    // The same bytes as the map in use: nothing to read or rebuild.
    if (adopted_msg_ && msg->binary == adopted_msg_->binary && msg->id == adopted_msg_->id &&
        msg->resolution == adopted_msg_->resolution && msg->data == adopted_msg_->data)
    {
      pending_msgs_.clear();
      *unchanged = true;
      return nullptr;
    }
    std::string error;
    std::unique_ptr<octomap::OcTree> tree = orchard_plumbing::octreeFromMessage(msg->binary, msg->id, msg->resolution, msg->data, &error);
    if (tree)
    {
      pending_msgs_.clear();
      adopted_msg_ = msg;
      return tree;
    }
    ++maps_rejected_;
    ROS_WARN_THROTTLE(5.0, "[orchard_planner::PlannerNode::takePendingMessage] ignoring a malformed map (%zu rejected so far): %s",
                      maps_rejected_, error.c_str());
  }
  return nullptr;
}

void PlannerNode::fetchMap()
{
  const std::size_t got = orchard_plumbing::fetchLatched<orchard_msgs::Octomap>(
      nh_, "octomap_binary", map_wait_,
      [this](const orchard_msgs::Octomap::ConstPtr& msg) { mapCallback(msg); });
  if (got == 0 && has_map_)
    ROS_WARN_THROTTLE(10.0, "[orchard_planner::PlannerNode::fetchMap] no map on %s within %.1f s: planning on "
                      "the previous one", nh_.resolveName("octomap_binary").c_str(), map_wait_);
}

bool PlannerNode::refreshMap(std::string* why)
{
  const double start = ros::WallTime::now().toSec();
  if (refresh_.due(start) || !has_map_)
  {
    if (map_on_request_ && !pending_)
      fetchMap();
    if (!pending_msgs_.empty())
    {
      bool unchanged = false;
      pending_ = takePendingMessage(&unchanged);
      if (unchanged)
        ++maps_unchanged_;
    }
    if (pending_)
      adoptPending();
    refresh_.recordRead(start, ros::WallTime::now().toSec());
    if (refresh_.lastCost() > 1.0)
      ROS_INFO_THROTTLE(60.0, "[orchard_planner::PlannerNode::refreshMap] reading the map took %.1f s: requests plan "
                        "on it for the next %.0f s (%s)", refresh_.lastCost(), refresh_.interval(),
                        refresh_.describe().c_str());
  }
  if (!has_map_)
  {
    *why = last_map_error_.empty() ? "no map received yet on " + nh_.resolveName("octomap_binary")
                                   : "the map is unusable: " + last_map_error_;
    return false;
  }
  return true;
}

void PlannerNode::adoptPending()
{
  const std::size_t nodes = pending_->size();
  const std::string error = planner_->setMap(std::move(pending_));
  pending_.reset();
  if (!error.empty())
  {
    // The previous, usable map (if any) stays in use.
    last_map_error_ = error;
    ROS_WARN("[orchard_planner::PlannerNode::adoptPending] map rejected: %s", error.c_str());
    return;
  }
  has_map_ = true;
  planner_->releaseMap();  // the node never changes the collision model: the distance map is all it needs
  const Box3& b = planner_->bounds();
  const DistanceMap& d = planner_->distanceMap();
  ROS_INFO("[orchard_planner::PlannerNode::adoptPending] new map: %zu nodes, bounds x [%.2f, %.2f] y [%.2f, %.2f] "
           "z [%.2f, %.2f] m, distance map %zu cells at %.3f m (coarsening %d) %s in %.2f s; %zu maps received, "
           "%zu identical to the one in use",
           nodes, b.min.x, b.max.x, b.min.y, b.max.y, b.min.z, b.max.z, d.cells(), d.resolution(), d.coarsening(),
           d.lastBuildReused() ? "kept (same obstacles)" : "rebuilt", d.buildSeconds(), maps_received_,
           maps_unchanged_);
}

bool PlannerNode::planPath(orchard_msgs::PlanPath::Request& req, orchard_msgs::PlanPath::Response& res)
{
  res.success = false;
  res.length = 0.0;
  res.planning_time = 0.0;
  res.path.header.frame_id = frame_id_;
  res.path.header.stamp = ros::Time::now();
  for (const std::string* frame : { &req.start.header.frame_id, &req.goal.header.frame_id })
    if (!frame->empty() && *frame != frame_id_)
    {
      res.message = "INVALID_REQUEST: start and goal must be in frame '" + frame_id_ + "', not '" + *frame + "'";
      ROS_WARN("[orchard_planner::PlannerNode::planPath] %s", res.message.c_str());
      return true;
    }
  Pose start, goal;
  try
  {
    start = fromPoseMsg(req.start.pose);
    goal = fromPoseMsg(req.goal.pose);
  }
  catch (const std::invalid_argument& e)
  {
    res.message = std::string("INVALID_REQUEST: start or goal ") + e.what();
    ROS_WARN("[orchard_planner::PlannerNode::planPath] %s", res.message.c_str());
    return true;
  }
  std::string why;
  if (!refreshMap(&why))
  {
    res.message = std::string("NO_MAP: ") + why;
    ROS_WARN("[orchard_planner::PlannerNode::planPath] %s", res.message.c_str());
    return true;
  }
  PlanOptions options;
  options.planner = req.planner;
  options.time_limit = req.time_limit;
  const PlanResult result = planner_->plan(start, goal, options);
  res.success = result.ok();
  res.message = std::string(toString(result.status)) + ": " + result.message;
  res.length = result.length;
  res.planning_time = result.planning_time;
  if (result.ok())
  {
    res.path = toPathMsg(result.path, frame_id_, ros::Time::now());
    path_pub_.publish(res.path);
    ROS_INFO("[orchard_planner::PlannerNode::planPath] %s (%.3f s)", res.message.c_str(), res.planning_time);
  }
  else
    ROS_WARN("[orchard_planner::PlannerNode::planPath] %s (%.3f s)", res.message.c_str(), res.planning_time);
  return true;
}

}  // namespace orchard_planner
