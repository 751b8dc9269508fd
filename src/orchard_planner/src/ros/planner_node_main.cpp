// planner_node: serves /plan_path on the OctoMap from /octomap_binary or a map file (README.md).
#include <exception>

#include <ompl/util/Console.h>
#include <ros/ros.h>

#include <orchard_plumbing/node_help.h>

#include "orchard_planner/planner_node.h"

int main(int argc, char** argv)
{
  if (orchard_plumbing::printHelp(argc, argv, "planner_node",
                                 "Collision-free 3D paths with OMPL on the OctoMap from /octomap_binary or a map\n"
                                 "file: service /plan_path (orchard_msgs/PlanPath). Parameters: config/planner.yaml\n"
                                 "and the orchard_planner README."))
    return 0;
  ros::init(argc, argv, "planner_node");
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  ros::NodeHandle nh, private_nh("~");
  try
  {
    orchard_planner::PlannerNode node(nh, private_nh);
    ros::spin();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("[orchard_planner::planner_node] %s", e.what());
    return 1;
  }
  return 0;
}
