// Table-driven ROS parameter reading for C++ nodes and nodelets. Each field's default is stated
// once, as the struct's initial value: a key absent from the parameter server leaves it alone.
// A key that is present must have the field's type (bool must be a bool, int an int, a double may
// be an int or a double, a string a string) and lie in the given range. Every name a reader was
// asked for is remembered, so refuseUnknown() can reject the keys nobody reads: a misspelt key
// must not silently leave a default in place.
//
//   orchard_plumbing::ParamReader in(pnh);
//   in.read("resolution", &config.resolution, 0.001, 10.0);
//   ParamReader sensor = in.scope("sensor_model");   // "sensor_model/hit", ...
//   sensor.read("hit", &config.prob_hit);
//   in.refuseUnknown();                              // throws ParamError naming the key
#pragma once

#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <XmlRpcValue.h>
#include <ros/node_handle.h>

namespace orchard_plumbing
{
// A bad parameter: key() is its name relative to the node handle ("sensor_model/hit").
class ParamError : public std::runtime_error
{
public:
  ParamError(const std::string& key, const std::string& message)
    : std::runtime_error(key + ": " + message), key_(key), message_(message)
  {
  }
  const std::string& key() const { return key_; }
  const std::string& message() const { return message_; }  // what() without the key

private:
  std::string key_, message_;
};

class ParamReader
{
public:
  // Names are relative to `nh`'s namespace (a private node handle: the node's ~ keys).
  explicit ParamReader(const ros::NodeHandle& nh) : known_(std::make_shared<Known>())
  {
    namespace_ = nh.getNamespace();
    get_ = [nh](const std::string& key, XmlRpc::XmlRpcValue* v) { return nh.getParam(key, *v); };
    list_ = [nh]() {
      std::vector<std::string> names, relative;
      ros::NodeHandle(nh).getParamNames(names);
      const std::string ns = nh.getNamespace() == "/" ? "/" : nh.getNamespace() + "/";
      for (const std::string& full : names)
        if (full.compare(0, ns.size(), ns) == 0)
          relative.push_back(full.substr(ns.size()));
      return relative;
    };
  }

  // Reads from a fixed set of values ("section/key" -> value): tests and master-free tools.
  explicit ParamReader(const std::map<std::string, XmlRpc::XmlRpcValue>& values)
    : namespace_("(values)"), known_(std::make_shared<Known>())
  {
    get_ = [values](const std::string& key, XmlRpc::XmlRpcValue* v) {
      const auto it = values.find(key);
      if (it == values.end())
        return false;
      *v = it->second;
      return true;
    };
    list_ = [values]() {
      std::vector<std::string> names;
      for (const auto& kv : values)
        names.push_back(kv.first);
      return names;
    };
  }

  // A reader of the keys under `ns` ("collection" -> "collection/hfov") that shares this reader's
  // known names, so one refuseUnknown() covers both.
  ParamReader scope(const std::string& ns) const
  {
    ParamReader sub = *this;
    sub.prefix_ = prefix_ + ns + "/";
    return sub;
  }

  // Each read returns true when the key was set (and *value replaced), false when absent.
  bool read(const std::string& name, bool* value) const
  {
    XmlRpc::XmlRpcValue v;
    if (!fetch(name, &v))
      return false;
    if (v.getType() != XmlRpc::XmlRpcValue::TypeBoolean)
      throw ParamError(key(name), "must be true or false, not " + describe(v));
    *value = static_cast<bool>(v);
    return true;
  }

  bool read(const std::string& name, int* value, int lo = std::numeric_limits<int>::min(),
            int hi = std::numeric_limits<int>::max()) const
  {
    XmlRpc::XmlRpcValue v;
    if (!fetch(name, &v))
      return false;
    if (v.getType() != XmlRpc::XmlRpcValue::TypeInt)
      throw ParamError(key(name), "must be an integer, not " + describe(v));
    const int x = static_cast<int>(v);
    checkRange(name, x, lo, hi);
    *value = x;
    return true;
  }

  // A count: an integer >= lo (lo >= 0).
  bool read(const std::string& name, std::size_t* value, std::size_t lo = 0,
            std::size_t hi = static_cast<std::size_t>(std::numeric_limits<int>::max())) const
  {
    int x = 0;
    if (!read(name, &x, 0, std::numeric_limits<int>::max()))
      return false;
    checkRange(name, static_cast<std::size_t>(x), lo, hi);
    *value = static_cast<std::size_t>(x);
    return true;
  }

  // An int is taken as a double (YAML "2" for "2.0"). Without a range a double may be anything
  // finite or infinite but not NaN.
  bool read(const std::string& name, double* value, double lo = -std::numeric_limits<double>::infinity(),
            double hi = std::numeric_limits<double>::infinity()) const
  {
    XmlRpc::XmlRpcValue v;
    if (!fetch(name, &v))
      return false;
    double x;
    if (v.getType() == XmlRpc::XmlRpcValue::TypeInt)
      x = static_cast<int>(v);
    else if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble)
      x = static_cast<double>(v);
    else
      throw ParamError(key(name), "must be a number, not " + describe(v));
    if (std::isnan(x))
      throw ParamError(key(name), "is NaN");
    checkRange(name, x, lo, hi);
    *value = x;
    return true;
  }

  bool read(const std::string& name, std::string* value) const
  {
    XmlRpc::XmlRpcValue v;
    if (!fetch(name, &v))
      return false;
    if (v.getType() != XmlRpc::XmlRpcValue::TypeString)
      throw ParamError(key(name), "must be a string, not " + describe(v));
    *value = static_cast<std::string>(v);
    return true;
  }

  // Reads the raw value of a key another table interprets (e.g. a ROS-free config's text loader);
  // the key counts as known either way.
  bool readRaw(const std::string& name, XmlRpc::XmlRpcValue* value) const { return fetch(name, value); }

  // Marks a key as known without reading it here.
  void allow(const std::string& name) const { known_->names.insert(key(name)); }

  // The names read (or allowed) so far, relative to the node handle.
  const std::set<std::string>& knownKeys() const { return known_->names; }

  // Throws ParamError naming the first key under the node handle's namespace that no read() or
  // allow() asked for. Call it after every read.
  void refuseUnknown() const
  {
    const std::vector<std::string> unknown = unknownKeys();
    if (!unknown.empty())
      throw ParamError(unknown.front(), "unknown parameter (misspelt?) under " + namespace_);
  }

  std::vector<std::string> unknownKeys() const
  {
    std::vector<std::string> unknown;
    for (const std::string& name : list_())
      if (!known_->names.count(name))
        unknown.push_back(name);
    return unknown;
  }

private:
  struct Known
  {
    std::set<std::string> names;
  };

  std::string key(const std::string& name) const { return prefix_ + name; }

  bool fetch(const std::string& name, XmlRpc::XmlRpcValue* v) const
  {
    known_->names.insert(key(name));
    return get_(key(name), v);
  }

  template <typename T>
  void checkRange(const std::string& name, T x, T lo, T hi) const
  {
    if (x >= lo && x <= hi)
      return;
    std::ostringstream s;
    s.precision(12);
    s << x << " is outside [" << lo << ", " << hi << "]";
    throw ParamError(key(name), s.str());
  }

  static std::string describe(XmlRpc::XmlRpcValue& v)
  {
    switch (v.getType())
    {
      case XmlRpc::XmlRpcValue::TypeBoolean:
        return std::string("the boolean ") + (static_cast<bool>(v) ? "true" : "false");
      case XmlRpc::XmlRpcValue::TypeInt:
        return "the integer " + std::to_string(static_cast<int>(v));
      case XmlRpc::XmlRpcValue::TypeDouble:
      {
        std::ostringstream s;
        s << "the number " << static_cast<double>(v);
        return s.str();
      }
      case XmlRpc::XmlRpcValue::TypeString:
        return "the string '" + static_cast<std::string>(v) + "'";
      case XmlRpc::XmlRpcValue::TypeArray:
        return "a list";
      case XmlRpc::XmlRpcValue::TypeStruct:
        return "a dictionary";
      default:
        return "a value of another type";
    }
  }

  std::string namespace_;
  std::function<bool(const std::string&, XmlRpc::XmlRpcValue*)> get_;
  std::function<std::vector<std::string>()> list_;  // every key under the namespace, relative
  std::string prefix_;
  std::shared_ptr<Known> known_;
};

}  // namespace orchard_plumbing
