#include "orchard_pcp/ros/ros_params.h"

#include <XmlRpcValue.h>

#include <cmath>
#include <map>
#include <sstream>

#include <orchard_plumbing/params.h>

namespace orchard_pcp {

namespace {

// The pipeline's table (parameterTable) reads text: a ROS value as the text YAML would give.
std::string asText(const std::string& name, XmlRpc::XmlRpcValue& v) {
  std::ostringstream os;
  os.precision(12);
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return static_cast<bool>(v) ? "true" : "false";
    case XmlRpc::XmlRpcValue::TypeInt:
      return std::to_string(static_cast<int>(v));
    case XmlRpc::XmlRpcValue::TypeDouble:
      os << static_cast<double>(v);
      return os.str();
    case XmlRpc::XmlRpcValue::TypeString:
      return static_cast<std::string>(v);
    default:
      throw ConfigError(name, "is not a number, a boolean or a string");
  }
}

void range(const std::string& name, double v, double lo, double hi, bool lo_open = false) {
  if (!std::isfinite(v) || (lo_open ? v <= lo : v < lo) || v > hi) {
    std::ostringstream os;
    os << v << " is outside " << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
    throw ConfigError(name, os.str());
  }
}

void readOptions(const orchard_plumbing::ParamReader& in, NodeOptions& o) {
  in.read("input", &o.input);
  in.read("map_frame", &o.map_frame);
  in.read("publish_map_detections", &o.publish_map_detections);
  in.read("publish_trunk_views", &o.publish_trunk_views);
  in.read("gravity_from_tf", &o.gravity_from_tf);
  in.read("tf_timeout", &o.tf_timeout);
  in.read("queue_size", &o.queue_size);
  in.read("depth_scale", &o.depth_scale);
  in.read("depth_min", &o.depth_min);
  in.read("depth_max", &o.depth_max);
  in.read("marker_lifetime", &o.marker_lifetime);
  in.read("debug_clouds", &o.debug_clouds);
}

}  // namespace

void validate(const NodeOptions& o) {
  if (o.input != "cloud" && o.input != "depth") throw ConfigError("input", "'" + o.input + "' is not cloud or depth");
  if (o.map_frame.empty()) throw ConfigError("map_frame", "must not be empty");
  range("tf_timeout", o.tf_timeout, 0.0, 10.0);
  range("queue_size", o.queue_size, 1, 100);
  range("depth_scale", o.depth_scale, 0.0, 1.0, true);
  range("depth_min", o.depth_min, 0.0, 100.0);
  range("depth_max", o.depth_max, o.depth_min, 1000.0, true);
  range("marker_lifetime", o.marker_lifetime, 0.0, 3600.0);
}

void readParameters(const ros::NodeHandle& pnh, Config& config, NodeOptions& options) {
  try {
    const orchard_plumbing::ParamReader in(pnh);
    // Unknown keys first: a typo must not silently leave a default in place.
    for (const auto& p : parameterTable()) in.allow(p.name);
    NodeOptions o = options;
    readOptions(in, o);
    in.refuseUnknown();
    std::map<std::string, std::string> values;
    for (const auto& p : parameterTable()) {
      XmlRpc::XmlRpcValue v;
      if (in.readRaw(p.name, &v)) values[p.name] = asText(p.name, v);
    }
    Config c = config;
    applyParams(c, values);
    validate(o);
    config = c;
    options = o;
  } catch (const orchard_plumbing::ParamError& e) {
    throw ConfigError(e.key(), e.message());
  }
}

}  // namespace orchard_pcp
