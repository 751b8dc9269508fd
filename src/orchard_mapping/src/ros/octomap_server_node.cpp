// Node shell around OctomapServer (octomap_server's octomap_server_node.cpp).
#include <exception>

#include <ros/ros.h>

#include <orchard_plumbing/node_help.h>

#include "orchard_mapping/octomap_server.h"

int main(int argc, char** argv)
{
  if (orchard_plumbing::printHelp(argc, argv, "octomap_server_node",
                                 "OctoMap occupancy mapping of cloud_in (sensor_msgs/PointCloud2) in the style of\n"
                                 "octomap_server: octomap_binary, octomap_point_cloud_centers, ~save_map, ~reset.\n"
                                 "Parameters: config/octomap_server.yaml and the orchard_mapping README; usually\n"
                                 "run as the nodelet by octomap_server.launch."))
    return 0;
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
