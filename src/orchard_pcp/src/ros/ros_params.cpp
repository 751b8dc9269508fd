#include "orchard_pcp/ros/ros_params.h"

#include <XmlRpcValue.h>

#include <cmath>
#include <set>
#include <sstream>

namespace orchard_pcp {

const char* const NodeOptions::kKeys[] = {"input",      "map_frame",   "publish_map_detections", "gravity_from_tf",
                                          "tf_timeout", "queue_size",  "depth_scale",            "depth_min",
                                          "depth_max",  "marker_lifetime", "debug_clouds",       nullptr};

namespace {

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

template <typename T>
void get(const ros::NodeHandle& pnh, const std::string& name, T& value) {
  XmlRpc::XmlRpcValue v;
  if (!pnh.getParam(name, v)) return;
  if (std::is_same<T, bool>::value) {
    if (v.getType() != XmlRpc::XmlRpcValue::TypeBoolean) throw ConfigError(name, "must be true or false");
    value = static_cast<bool>(v);
  } else if (std::is_same<T, int>::value) {
    if (v.getType() != XmlRpc::XmlRpcValue::TypeInt) throw ConfigError(name, "must be an integer");
    value = static_cast<int>(v);
  } else if (std::is_floating_point<T>::value) {
    if (v.getType() == XmlRpc::XmlRpcValue::TypeInt)
      value = static_cast<int>(v);
    else if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble)
      value = static_cast<double>(v);
    else
      throw ConfigError(name, "must be a number");
  }
}

void getString(const ros::NodeHandle& pnh, const std::string& name, std::string& value) {
  XmlRpc::XmlRpcValue v;
  if (!pnh.getParam(name, v)) return;
  if (v.getType() != XmlRpc::XmlRpcValue::TypeString) throw ConfigError(name, "must be a string");
  value = static_cast<std::string>(v);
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
  // Unknown keys first: a typo must not silently leave a default in place.
  std::set<std::string> known;
  for (const auto& p : parameterTable()) known.insert(p.name);
  for (int i = 0; NodeOptions::kKeys[i]; ++i) known.insert(NodeOptions::kKeys[i]);
  std::vector<std::string> names;
  ros::NodeHandle(pnh).getParamNames(names);
  const std::string prefix = pnh.getNamespace() + "/";
  for (const auto& full : names) {
    if (full.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string key = full.substr(prefix.size());
    if (!known.count(key)) throw ConfigError(key, "unknown parameter");
  }
  std::map<std::string, std::string> values;
  for (const auto& p : parameterTable()) {
    XmlRpc::XmlRpcValue v;
    if (pnh.getParam(p.name, v)) values[p.name] = asText(p.name, v);
  }
  Config c = config;
  applyParams(c, values);
  NodeOptions o = options;
  getString(pnh, "input", o.input);
  getString(pnh, "map_frame", o.map_frame);
  get(pnh, "publish_map_detections", o.publish_map_detections);
  get(pnh, "gravity_from_tf", o.gravity_from_tf);
  get(pnh, "tf_timeout", o.tf_timeout);
  get(pnh, "queue_size", o.queue_size);
  get(pnh, "depth_scale", o.depth_scale);
  get(pnh, "depth_min", o.depth_min);
  get(pnh, "depth_max", o.depth_max);
  get(pnh, "marker_lifetime", o.marker_lifetime);
  get(pnh, "debug_clouds", o.debug_clouds);
  validate(o);
  config = c;
  options = o;
}

}  // namespace orchard_pcp
