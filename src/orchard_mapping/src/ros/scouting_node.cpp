// scouting_node: the scouting waypoints of eq. 1 (paper section 4.1) as a service.
// Service ~get_scouting_waypoints (orchard_msgs/GetScoutingWaypoints): the request's field,
// tallest tree, FoV, gimbal angle, clearance and margin are taken as given (invalid ones give
// success = false and the reason); the waypoints come back in ~frame_id, placed by the field
// pose parameters ~field_origin_x, ~field_origin_y (m) and ~field_yaw (deg).
#include <cmath>

#include <geometry_msgs/Pose.h>
#include <orchard_msgs/GetScoutingWaypoints.h>
#include <ros/ros.h>

#include <orchard_plumbing/node_help.h>
#include <orchard_plumbing/params.h>
#include <orchard_plumbing/rotation.h>

#include "orchard_mapping/scouting.h"

namespace orchard_mapping
{
class ScoutingNode
{
public:
  ScoutingNode(ros::NodeHandle nh, ros::NodeHandle pnh) : nh_(nh), pnh_(pnh)
  {
    double yaw_deg = 0.0;
    const orchard_plumbing::ParamReader in(pnh_);
    in.read("frame_id", &frame_id_);
    in.read("field_origin_x", &pose_.x);
    in.read("field_origin_y", &pose_.y);
    in.read("field_yaw", &yaw_deg, -360.0, 360.0);
    in.refuseUnknown();
    pose_.yaw = yaw_deg * M_PI / 180.0;
    service_ = pnh_.advertiseService("get_scouting_waypoints", &ScoutingNode::serve, this);
    ROS_INFO("[orchard_mapping::ScoutingNode] field frame at (%.3f, %.3f) m, yaw %.2f deg in '%s'", pose_.x,
             pose_.y, yaw_deg, frame_id_.c_str());
  }

private:
  bool serve(orchard_msgs::GetScoutingWaypoints::Request& req, orchard_msgs::GetScoutingWaypoints::Response& res)
  {
    ScoutingField field;
    field.length = req.field_length;
    field.width = req.field_width;
    field.tallest_tree = req.tallest_tree;
    ScoutingConfig config;
    config.fov_horizontal_deg = req.fov_horizontal;
    config.gimbal_angle_deg = req.gimbal_angle;
    config.clearance = req.clearance;
    config.margin = req.margin;
    ScoutingPlan plan;
    const std::string error = planScouting(field, config, &plan);
    if (!error.empty())
    {
      res.success = false;
      res.message = error;
      ROS_WARN("[orchard_mapping::ScoutingNode::serve] refused: %s", error.c_str());
      return true;
    }
    res.success = true;
    res.step_length = plan.step_length;
    res.path_length = plan.path_length;
    res.waypoints.header.frame_id = frame_id_;
    res.waypoints.header.stamp = ros::Time::now();
    for (const ScoutingWaypoint& w : toMap(plan.waypoints, pose_))
    {
      geometry_msgs::Pose p;
      p.position.x = w.x;
      p.position.y = w.y;
      p.position.z = w.z;
      // The drone's yaw; the camera pitch is the request's gimbal_angle.
      p.orientation = orchard_plumbing::quaternionFromYaw(w.yaw);
      res.waypoints.poses.push_back(p);
    }
    char text[256];
    std::snprintf(text, sizeof(text), "%zu waypoints on %zu lines, SL %.3f m at %.2f m, path %.2f m",
                  plan.waypoints.size(), plan.lines, plan.step_length, plan.altitude, plan.path_length);
    res.message = text;
    ROS_INFO("[orchard_mapping::ScoutingNode::serve] %s", text);
    return true;
  }

  ros::NodeHandle nh_, pnh_;
  std::string frame_id_ = "map";
  FieldPose pose_;
  ros::ServiceServer service_;
};
}  // namespace orchard_mapping

int main(int argc, char** argv)
{
  if (orchard_plumbing::printHelp(argc, argv, "scouting_node",
                                 "The paper's eq. 1 scouting waypoints as a service: ~get_scouting_waypoints\n"
                                 "(orchard_msgs/GetScoutingWaypoints, boustrophedon over the M x N field).\n"
                                 "Parameters: ~frame_id and the field pose (README.md); the flight parameters come in each request\n"
                                 "(orchard_bringup/config/scouting.yaml)."))
    return 0;
  ros::init(argc, argv, "scouting");
  // The handles outlive the node: the last one gone shuts roscpp down, and the message with it.
  ros::NodeHandle nh, pnh("~");
  try
  {
    orchard_mapping::ScoutingNode node(nh, pnh);
    ros::spin();
  }
  catch (const orchard_plumbing::ParamError& e)
  {
    ROS_FATAL("[orchard_mapping::ScoutingNode] bad parameter %s/%s", pnh.getNamespace().c_str(), e.what());
    return 1;
  }
  return 0;
}
