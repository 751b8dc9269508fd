// synthetic_map_publisher: publishes a synthetic orchard OctoMap (synthetic_map.h) latched on
// octomap_binary, and optionally writes it to a .bt file. For the rostest, demos and rviz
// without the simulator.
#include <string>

#include <ros/ros.h>

#include <orchard_msgs/Octomap.h>

#include <orchard_plumbing/node_help.h>
#include <orchard_plumbing/params.h>

#include <orchard_plumbing/octree_io.h>
#include "orchard_planner/synthetic_map.h"

int main(int argc, char** argv)
{
  if (orchard_plumbing::printHelp(argc, argv, "synthetic_map_publisher",
                                 "Publishes a synthetic orchard OctoMap latched on octomap_binary (~rows,\n"
                                 "~trees_per_row, ~row_spacing, ~tree_spacing, ~seed, ~output_file ...): for the\n"
                                 "planner without the simulator."))
    return 0;
  ros::init(argc, argv, "synthetic_map_publisher");
  ros::NodeHandle nh, pnh("~");
  orchard_planner::OrchardSpec spec;
  int seed = static_cast<int>(spec.seed);
  std::string frame_id, output_file;
  frame_id = "map";
  try
  {
    const orchard_plumbing::ParamReader in(pnh);
    in.read("rows", &spec.rows);
    in.read("trees_per_row", &spec.trees_per_row);
    in.read("row_spacing", &spec.row_spacing);
    in.read("tree_spacing", &spec.tree_spacing);
    in.read("row_angle", &spec.row_angle_deg);
    in.read("height_min", &spec.height_min);
    in.read("height_max", &spec.height_max);
    in.read("resolution", &spec.resolution);
    in.read("seed", &seed, 0);
    in.read("frame_id", &frame_id);
    in.read("output_file", &output_file);
    in.refuseUnknown();
  }
  catch (const orchard_plumbing::ParamError& e)
  {
    ROS_FATAL("[orchard_planner::synthetic_map_publisher] bad parameter %s/%s", pnh.getNamespace().c_str(), e.what());
    return 1;
  }
  spec.seed = static_cast<std::uint32_t>(seed);
  if (spec.rows < 1 || spec.trees_per_row < 1 || !(spec.resolution > 0.0) || !(spec.row_spacing > 0.0) ||
      !(spec.tree_spacing > 0.0) || !(spec.height_max >= spec.height_min) || !(spec.height_min > spec.crown_base))
  {
    ROS_FATAL("[orchard_planner::synthetic_map_publisher] rows, trees_per_row >= 1, spacings and resolution > 0, "
              "height_max >= height_min > %.2f m required",
              spec.crown_base);
    return 1;
  }
  const orchard_planner::Orchard orchard = orchard_planner::makeOrchard(spec);
  if (!output_file.empty() && !orchard.tree->writeBinaryConst(output_file))
  {
    ROS_FATAL("[orchard_planner::synthetic_map_publisher] cannot write '%s'", output_file.c_str());
    return 1;
  }
  ros::Publisher pub = nh.advertise<orchard_msgs::Octomap>("octomap_binary", 1, true);
  orchard_msgs::Octomap msg;
  msg.header.frame_id = frame_id;
  msg.header.stamp = ros::Time::now();
  msg.binary = true;
  msg.id = "OcTree";
  msg.resolution = spec.resolution;
  orchard_plumbing::octreeToBinaryData(*orchard.tree, &msg.data);
  pub.publish(msg);
  ROS_INFO("[orchard_planner::synthetic_map_publisher] %d x %d trees, %zu nodes at %.3f m on %s%s%s", spec.rows,
           spec.trees_per_row, orchard.tree->size(), spec.resolution, pub.getTopic().c_str(),
           output_file.empty() ? "" : ", written to ", output_file.c_str());
  ros::spin();
  return 0;
}
