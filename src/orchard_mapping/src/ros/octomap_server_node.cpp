// Node shell around OctomapServer (octomap_server's octomap_server_node.cpp).
#include <exception>

#include <ros/ros.h>

#include "orchard_mapping/octomap_server.h"

int main(int argc, char** argv)
{
  ros::init(argc, argv, "octomap_server");
  try
  {
    orchard_mapping::OctomapServer server(ros::NodeHandle(), ros::NodeHandle("~"));
    ros::spin();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("[octomap_server] %s", e.what());
    return 1;
  }
  return 0;
}
