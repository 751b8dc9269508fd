// Reads orchard_pcp::Config from ROS parameters (every key of config/pcp.yaml under the node's
// private namespace, the struct's own values as defaults) and the nodelet's own options, with
// orchard_plumbing's ParamReader. Unknown keys, wrong types and out-of-range values are refused
// with ConfigError naming them.
#pragma once

#include <ros/node_handle.h>

#include <string>

#include "orchard_pcp/config.h"

namespace orchard_pcp {

// The nodelet's own parameters (README: "PcpNodelet / Parameters").
struct NodeOptions {
  std::string input = "cloud";        // cloud: subscribe `points`; depth: `depth` + `camera_info`
  std::string map_frame = "map";      // frame of detections_map and of gravity (REP-105)
  bool publish_map_detections = true; // also publish detections_map when tf allows
  bool publish_trunk_views = false;   // also publish stems measured alone (height NaN, trunk diameter)
  bool gravity_from_tf = true;        // height/axis gravity: world up from tf (else height/pitch_deg)
  double tf_timeout = 0.05;           // s to wait for a transform
  int queue_size = 1;                 // input queue (1: always the newest frame)
  double depth_scale = 0.001;         // m per unit of a 16UC1 depth image (realsense-ros: mm)
  double depth_min = 0.1;             // m, depth image: closer is invalid
  double depth_max = 10.0;            // m, depth image: farther is invalid
  double marker_lifetime = 1.0;       // s
  bool debug_clouds = false;          // publish every debug cloud even without subscribers
};

void validate(const NodeOptions& options);

// Fills `config` and `options` from `pnh`; throws ConfigError on an unknown key, a wrong type or
// a value out of range.
void readParameters(const ros::NodeHandle& pnh, Config& config, NodeOptions& options);

}  // namespace orchard_pcp
