// Parameter table of the pipeline: one entry per parameter with its parser, printer and range,
// so that the YAML loader, the ROS parameter reader, the validation and the log all agree.
#include "orchard_pcp/config.h"

#include <yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <limits>
#include <memory>
#include <sstream>
#include <utility>

namespace orchard_pcp {
namespace {

struct Entry {
  ParamInfo info;
  std::function<std::string(const Config&)> get;
  std::function<void(Config&, const std::string&)> set;
  std::function<void(const Config&)> check;
};

std::string fmt(double v) {
  std::ostringstream os;
  os << std::setprecision(10) << v;
  return os.str();
}

double parseDouble(const std::string& name, const std::string& text) {
  const char* s = text.c_str();
  char* end = nullptr;
  errno = 0;
  double v = std::strtod(s, &end);
  while (end && *end == ' ') ++end;
  if (text.empty() || end == s || (end && *end != '\0') || errno == ERANGE)
    throw ConfigError(name, "'" + text + "' is not a number");
  return v;
}

long long parseInt(const std::string& name, const std::string& text) {
  const char* s = text.c_str();
  char* end = nullptr;
  errno = 0;
  long long v = std::strtoll(s, &end, 10);
  if (!text.empty() && end && *end == '.') {  // "50.0" from a launch file: integral float
    double d = parseDouble(name, text);
    if (std::floor(d) == d && std::fabs(d) < 1e15) return static_cast<long long>(d);
    throw ConfigError(name, "'" + text + "' is not an integer");
  }
  while (end && *end == ' ') ++end;
  if (text.empty() || end == s || (end && *end != '\0') || errno == ERANGE)
    throw ConfigError(name, "'" + text + "' is not an integer");
  return v;
}

bool parseBool(const std::string& name, const std::string& text) {
  if (text == "true" || text == "True" || text == "TRUE" || text == "1" || text == "yes") return true;
  if (text == "false" || text == "False" || text == "FALSE" || text == "0" || text == "no") return false;
  throw ConfigError(name, "'" + text + "' is not true or false");
}

// Interval [lo, hi] with optional open ends; "(0, 1]" style text.
struct Range {
  double lo, hi;
  bool lo_open, hi_open;
  std::string text() const {
    std::ostringstream os;
    os << (lo_open ? "(" : "[") << fmt(lo) << ", " << fmt(hi) << (hi_open ? ")" : "]");
    return os.str();
  }
  bool contains(double v) const {
    if (!std::isfinite(v)) return false;
    if (lo_open ? v <= lo : v < lo) return false;
    if (hi_open ? v >= hi : v > hi) return false;
    return true;
  }
};

Range closed(double lo, double hi) { return {lo, hi, false, false}; }
Range leftOpen(double lo, double hi) { return {lo, hi, true, false}; }

void checkRange(const std::string& name, double v, const Range& r) {
  if (!r.contains(v)) throw ConfigError(name, fmt(v) + " is outside " + r.text());
}

Entry doubleEntry(const std::string& name, double& (*ref)(Config&), Range r, const std::string& doc) {
  Entry e;
  e.info = {name, "double", r.text(), doc};
  e.get = [ref](const Config& c) { return fmt(ref(const_cast<Config&>(c))); };
  e.set = [ref, name](Config& c, const std::string& t) { ref(c) = parseDouble(name, t); };
  e.check = [ref, name, r](const Config& c) { checkRange(name, ref(const_cast<Config&>(c)), r); };
  return e;
}

Entry intEntry(const std::string& name, int& (*ref)(Config&), Range r, const std::string& doc) {
  Entry e;
  e.info = {name, "int", r.text(), doc};
  e.get = [ref](const Config& c) { return std::to_string(ref(const_cast<Config&>(c))); };
  e.set = [ref, name](Config& c, const std::string& t) {
    long long v = parseInt(name, t);
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
      throw ConfigError(name, t + " does not fit an int");
    ref(c) = static_cast<int>(v);
  };
  e.check = [ref, name, r](const Config& c) { checkRange(name, ref(const_cast<Config&>(c)), r); };
  return e;
}

Entry boolEntry(const std::string& name, bool& (*ref)(Config&), const std::string& doc) {
  Entry e;
  e.info = {name, "bool", "true|false", doc};
  e.get = [ref](const Config& c) { return std::string(ref(const_cast<Config&>(c)) ? "true" : "false"); };
  e.set = [ref, name](Config& c, const std::string& t) { ref(c) = parseBool(name, t); };
  e.check = [](const Config&) {};
  return e;
}

template <typename E>
Entry choiceEntry(const std::string& name, E& (*ref)(Config&), std::vector<std::pair<std::string, E>> choices,
                  const std::string& doc) {
  std::string names;
  for (const auto& ch : choices) names += (names.empty() ? "" : "|") + ch.first;
  Entry e;
  e.info = {name, names, names, doc};
  e.get = [ref, choices](const Config& c) {
    E v = ref(const_cast<Config&>(c));
    for (const auto& ch : choices)
      if (ch.second == v) return ch.first;
    return std::string("?");
  };
  e.set = [ref, name, choices, names](Config& c, const std::string& t) {
    for (const auto& ch : choices)
      if (ch.first == t) {
        ref(c) = ch.second;
        return;
      }
    throw ConfigError(name, "'" + t + "' is not one of " + names);
  };
  e.check = [](const Config&) {};
  return e;
}

#define REF(T, path) +[](Config& c) -> T& { return c.path; }

const std::vector<Entry>& table() {
  static const std::vector<Entry> entries = [] {
    const std::vector<std::pair<std::string, Impl>> impls = {{"pcl", Impl::kPcl}, {"fast", Impl::kFast}};
    std::vector<Entry> t;
    t.push_back(choiceEntry<Order>("order", REF(Order, order),
                                   {{"paper", Order::kPaper}, {"crop_first", Order::kCropFirst}},
                                   "stage order: paper = fig. 6 (NaN, voxel, ROI, ...); crop_first = NaN "
                                   "removal and ROI crop (grown by two voxel diagonals) in one pass, then the voxel "
                                   "grid and the exact crop: the same voxels"));
    t.push_back(doubleEntry("range_max", REF(double, range_max), leftOpen(0.0, 1000.0),
                            "m, points farther from the camera are dropped with the NaNs, before the voxel grid "
                            "(sec. 6's NaN removal): no D435i depth is data beyond ~10 m, and saturated pixels "
                            "(65.535 m) would overflow the voxel index"));
    t.push_back(boolEntry("voxel/enabled", REF(bool, voxel.enabled), "voxel-grid downsampling (sec. 6)"));
    t.push_back(doubleEntry("voxel/leaf_size", REF(double, voxel.leaf_size), closed(0.001, 0.5),
                            "m, voxel edge (sec. 6 gives no value)"));
    t.push_back(choiceEntry<Impl>("voxel/impl", REF(Impl, voxel.impl), impls,
                                  "pcl = pcl::VoxelGrid; fast = radix-sorted voxel keys, same voxels and centroids"));
    t.push_back(choiceEntry<RoiShape>("roi/shape", REF(RoiShape, roi.shape),
                                      {{"frustum", RoiShape::kFrustum}, {"box", RoiShape::kBox}},
                                      "ROI around the image centre (sec. 6): frustum (angles) or box (m)"));
    t.push_back(doubleEntry("roi/half_angle_x_deg", REF(double, roi.half_angle_x_deg), leftOpen(0.0, 89.0),
                            "deg, frustum half width left/right of the optical axis"));
    t.push_back(doubleEntry("roi/half_angle_y_deg", REF(double, roi.half_angle_y_deg), leftOpen(0.0, 89.0),
                            "deg, frustum half height above/below the optical axis"));
    t.push_back(doubleEntry("roi/z_min", REF(double, roi.z_min), closed(0.0, 50.0), "m, frustum near limit"));
    t.push_back(doubleEntry("roi/z_max", REF(double, roi.z_max), leftOpen(0.0, 100.0), "m, frustum far limit"));
    t.push_back(doubleEntry("roi/x_min", REF(double, roi.x_min), closed(-100.0, 100.0), "m, box"));
    t.push_back(doubleEntry("roi/x_max", REF(double, roi.x_max), closed(-100.0, 100.0), "m, box"));
    t.push_back(doubleEntry("roi/y_min", REF(double, roi.y_min), closed(-100.0, 100.0), "m, box"));
    t.push_back(doubleEntry("roi/y_max", REF(double, roi.y_max), closed(-100.0, 100.0), "m, box"));
    t.push_back(doubleEntry("roi/box_z_min", REF(double, roi.box_z_min), closed(0.0, 100.0), "m, box"));
    t.push_back(doubleEntry("roi/box_z_max", REF(double, roi.box_z_max), leftOpen(0.0, 100.0), "m, box"));
    t.push_back(boolEntry("outliers/enabled", REF(bool, outliers.enabled), "statistical outlier removal (sec. 6)"));
    t.push_back(intEntry("outliers/mean_k", REF(int, outliers.mean_k), closed(1, 1000), "neighbours (sec. 6: 50)"));
    t.push_back(doubleEntry("outliers/stddev_mul", REF(double, outliers.stddev_mul), closed(0.0, 100.0),
                            "std devs above the mean distance (sec. 6: 1)"));
    t.push_back(choiceEntry<Impl>("outliers/impl", REF(Impl, outliers.impl), impls,
                                  "pcl = pcl::StatisticalOutlierRemoval (k-d tree); fast = exact k nearest "
                                  "neighbours from a voxel hash, same statistic"));
    t.push_back(boolEntry("mls/enabled", REF(bool, mls.enabled), "moving least squares resampling (sec. 6)"));
    t.push_back(doubleEntry("mls/search_radius", REF(double, mls.search_radius), leftOpen(0.0, 1.0),
                            "m, MLS neighbourhood (sec. 6 gives no value)"));
    t.push_back(intEntry("mls/polynomial_order", REF(int, mls.polynomial_order), closed(0, 3),
                         "MLS polynomial (0, 1: the plane only, as PCL); impl fast: up to 2"));
    t.push_back(choiceEntry<Impl>("mls/impl", REF(Impl, mls.impl), impls,
                                  "pcl = pcl::MovingLeastSquares; fast = the same projection (plane, quadratic "
                                  "fit, weights) with neighbours from a voxel hash"));
    t.push_back(boolEntry("ground/enabled", REF(bool, ground.enabled), "RANSAC removal of the largest plane (sec. 6)"));
    t.push_back(doubleEntry("ground/distance_threshold", REF(double, ground.distance_threshold), leftOpen(0.0, 1.0),
                            "m, RANSAC inlier distance (sec. 6 gives no value)"));
    t.push_back(intEntry("ground/max_iterations", REF(int, ground.max_iterations), closed(1, 1000000),
                         "RANSAC iterations"));
    t.push_back(doubleEntry("ground/probability", REF(double, ground.probability), {0.0, 1.0, true, true},
                            "RANSAC probability of a good sample"));
    t.push_back(intEntry("ground/min_inliers", REF(int, ground.min_inliers), closed(0, 1000000000),
                         "a plane with fewer inliers is not removed"));
    t.push_back(doubleEntry("ground/max_tilt_deg", REF(double, ground.max_tilt_deg), closed(0.0, 90.0),
                            "deg, a plane whose normal is farther from up is no ground: nothing removed"));
    t.push_back(doubleEntry("ground/clearance", REF(double, ground.clearance), closed(0.0, 1.0),
                            "m, points less than this above the ground plane are removed with it (0: the paper)"));
    t.push_back(choiceEntry<Impl>("ground/impl", REF(Impl, ground.impl), impls,
                                  "pcl = pcl::SACSegmentation; fast = the same RANSAC (PCL's samples, "
                                  "hypotheses and refit) with a vectorized inlier count"));
    t.push_back(doubleEntry("cluster/tolerance", REF(double, cluster.tolerance), leftOpen(0.0, 2.0),
                            "m, Euclidean cluster tolerance (sec. 6: 0.1)"));
    t.push_back(choiceEntry<ClusterSearch>(
        "cluster/search", REF(ClusterSearch, cluster.search),
        {{"kdtree_sorted", ClusterSearch::kKdTreeSorted}, {"kdtree", ClusterSearch::kKdTreeUnsorted},
         {"grid", ClusterSearch::kGrid}},
        "PCL's sorted k-d tree (default), unsorted k-d tree, or a grid union-find (same clusters)"));
    t.push_back(boolEntry("cluster/merge_stacked", REF(bool, cluster.merge_stacked),
                          "join clusters stacked in height (trunk under a leafy crown's front) - beyond the paper"));
    t.push_back(doubleEntry("cluster/merge_gap", REF(double, cluster.merge_gap), leftOpen(0.0, 2.0),
                            "m, stacked clusters this close in height and in depth are one tree"));
    t.push_back(intEntry("checks/min_points", REF(int, checks.min_points), closed(1, 1000000000),
                         "smallest tree cluster (sec. 6: 250)"));
    t.push_back(doubleEntry("checks/boundary_margin", REF(double, checks.boundary_margin), closed(0.0, 1.0),
                            "m, a point this close to the ROI boundary makes the cluster partial (sec. 6: 0.05)"));
    t.push_back(doubleEntry("checks/min_height", REF(double, checks.min_height), closed(0.0, 20.0),
                            "m, a tree cluster is taller than this (sec. 6: 1.25)"));
    t.push_back(boolEntry("checks/taller_than_wide", REF(bool, checks.taller_than_wide),
                          "a tree cluster is taller than wide (sec. 6)"));
    t.push_back(doubleEntry("height/offset", REF(double, height.offset), closed(-1.0, 2.0),
                            "m added to max Y - min Y (sec. 6: 0.30)"));
    t.push_back(choiceEntry<HeightAxis>("height/axis", REF(HeightAxis, height.axis),
                                        {{"camera_y", HeightAxis::kCameraY}, {"gravity", HeightAxis::kGravity}},
                                        "camera_y = the optical Y axis (sec. 6); gravity = world up from the "
                                        "camera pose (tf) or height/pitch_deg"));
    t.push_back(doubleEntry("height/pitch_deg", REF(double, height.pitch_deg), closed(-90.0, 90.0),
                            "deg, camera pitch (+ = looking down) for the gravity axis when no pose is known"));
    t.push_back(choiceEntry<HeightReference>(
        "height/reference", REF(HeightReference, height.reference),
        {{"offset", HeightReference::kOffset}, {"plane", HeightReference::kPlane}, {"local", HeightReference::kLocal}},
        "offset = extent + height/offset (sec. 6); plane = top above the RANSAC plane; local = top above the "
        "ground points near the stem"));
    t.push_back(doubleEntry("height/ground_radius", REF(double, height.ground_radius), leftOpen(0.0, 5.0),
                            "m, local ground: ground points this close (horizontally) to the stem"));
    t.push_back(intEntry("height/ground_min_points", REF(int, height.ground_min_points), closed(1, 1000000),
                         "local ground needs this many points, else the plane"));
    t.push_back(boolEntry("measure/trunk", REF(bool, measure.trunk), "estimate the trunk diameter"));
    t.push_back(doubleEntry("measure/trunk_height", REF(double, measure.trunk_height), leftOpen(0.0, 3.0),
                            "m above the ground where the trunk is measured"));
    t.push_back(doubleEntry("measure/trunk_band", REF(double, measure.trunk_band), leftOpen(0.0, 1.0),
                            "m, thickness of the measured slice"));
    t.push_back(doubleEntry("measure/trunk_gap", REF(double, measure.trunk_gap), leftOpen(0.0, 1.0),
                            "m, a horizontal gap this wide separates the stem from vegetation in the slice"));
    t.push_back(intEntry("measure/trunk_min_points", REF(int, measure.trunk_min_points), closed(1, 1000000),
                         "points needed in the slice"));
    t.push_back(intEntry("measure/trunk_bands", REF(int, measure.trunk_bands), closed(1, 50),
                         "slices half a trunk_band apart from trunk_height up the stem; the lowest that agrees with "
                         "their median gives the diameter (vegetation widens the low ones, scaffolds the high ones)"));
    t.push_back(doubleEntry("measure/trunk_agreement", REF(double, measure.trunk_agreement), leftOpen(0.0, 1.0),
                            "relative: a slice this close to the slices' median diameter is the stem"));
    t.push_back(boolEntry("measure/crown", REF(bool, measure.crown), "estimate the crown width"));
    t.push_back(choiceEntry<CrownReach>(
        "measure/crown_reach", REF(CrownReach, measure.crown_reach),
        {{"across", CrownReach::kAcross}, {"horizontal", CrownReach::kHorizontal}},
        "crown width = twice the widest reach from the stem: across = across the view (one side's silhouette); "
        "horizontal = in any horizontal direction (the near side's depth too)"));
    t.push_back(doubleEntry("measure/stem_depth", REF(double, measure.stem_depth), leftOpen(0.0, 2.0),
                            "m, the bottom of the cluster that locates the stem"));
    t.push_back(boolEntry("measure/trunk_views", REF(bool, measure.trunk_views),
                          "also the stem of a cluster not seen whole, where its base and bands are in view"));
    t.push_back(intEntry("measure/trunk_view_min_points", REF(int, measure.trunk_view_min_points),
                         closed(1, 1000000000), "points a cluster needs to be measured as a stem alone"));
    return t;
  }();
  return entries;
}

#undef REF

const Entry& find(const std::string& name) {
  for (const auto& e : table())
    if (e.info.name == name) return e;
  throw ConfigError(name, "unknown parameter");
}

}  // namespace

Config Config::fast() {
  Config c;
  c.order = Order::kCropFirst;
  c.voxel.impl = Impl::kFast;
  c.outliers.impl = Impl::kFast;
  c.mls.impl = Impl::kFast;
  c.ground.impl = Impl::kFast;
  c.cluster.search = ClusterSearch::kGrid;
  return c;
}

std::vector<ParamInfo> parameterTable() {
  std::vector<ParamInfo> out;
  for (const auto& e : table()) out.push_back(e.info);
  return out;
}

void validate(const Config& c) {
  for (const auto& e : table()) e.check(c);
  if (c.roi.z_min >= c.roi.z_max)
    throw ConfigError("roi/z_max", fmt(c.roi.z_max) + " must be greater than roi/z_min " + fmt(c.roi.z_min));
  if (c.roi.x_min >= c.roi.x_max)
    throw ConfigError("roi/x_max", fmt(c.roi.x_max) + " must be greater than roi/x_min " + fmt(c.roi.x_min));
  if (c.roi.y_min >= c.roi.y_max)
    throw ConfigError("roi/y_max", fmt(c.roi.y_max) + " must be greater than roi/y_min " + fmt(c.roi.y_min));
  if (c.roi.box_z_min >= c.roi.box_z_max)
    throw ConfigError("roi/box_z_max",
                      fmt(c.roi.box_z_max) + " must be greater than roi/box_z_min " + fmt(c.roi.box_z_min));
  if (c.mls.impl == Impl::kFast && c.mls.polynomial_order > 2)
    throw ConfigError("mls/polynomial_order", std::to_string(c.mls.polynomial_order) +
                                                  " is outside [0, 2] for mls/impl fast (pcl allows [0, 3])");
  if (c.voxel.enabled && c.voxel.impl == Impl::kFast && c.voxel.leaf_size < 0.002)
    throw ConfigError("voxel/leaf_size", fmt(c.voxel.leaf_size) + " is outside [0.002, 0.5] for voxel/impl fast");
}

std::string getParam(const Config& config, const std::string& name) { return find(name).get(config); }

void setParam(Config& config, const std::string& name, const std::string& value) {
  find(name).set(config, value);
}

void applyParams(Config& config, const std::map<std::string, std::string>& values) {
  Config work = config;
  for (const auto& kv : values) setParam(work, kv.first, kv.second);
  validate(work);
  config = work;
}

namespace {

struct ParserGuard {
  yaml_parser_t parser;
  ParserGuard() { yaml_parser_initialize(&parser); }
  ~ParserGuard() { yaml_parser_delete(&parser); }
};

// Flattens nested mappings of scalars into "a/b" -> text.
std::map<std::string, std::string> parseYaml(const std::string& text, const std::string& origin) {
  ParserGuard guard;
  yaml_parser_set_input_string(&guard.parser, reinterpret_cast<const unsigned char*>(text.data()), text.size());
  std::map<std::string, std::string> out;
  std::vector<std::string> path;      // keys of the enclosing mappings
  std::vector<bool> expecting_key;    // per open mapping: next scalar is a key
  std::string pending_key;
  bool done = false;
  while (!done) {
    yaml_event_t ev;
    if (!yaml_parser_parse(&guard.parser, &ev)) {
      std::ostringstream os;
      os << "YAML error at line " << guard.parser.problem_mark.line + 1 << ": "
         << (guard.parser.problem ? guard.parser.problem : "unknown");
      throw ConfigError(origin, os.str());
    }
    std::unique_ptr<yaml_event_t, void (*)(yaml_event_t*)> hold(&ev, yaml_event_delete);
    auto here = [&]() {
      std::string p;
      for (const auto& k : path) p += (p.empty() ? "" : "/") + k;
      return p;
    };
    switch (ev.type) {
      case YAML_STREAM_END_EVENT:
        done = true;
        break;
      case YAML_MAPPING_START_EVENT:
        if (!expecting_key.empty()) {
          if (expecting_key.back()) throw ConfigError(origin, "a mapping used as a key");
          path.push_back(pending_key);
          expecting_key.back() = true;
        }
        expecting_key.push_back(true);
        break;
      case YAML_MAPPING_END_EVENT:
        expecting_key.pop_back();
        if (!path.empty() && !expecting_key.empty()) path.pop_back();
        break;
      case YAML_SEQUENCE_START_EVENT: {
        std::string where = here();
        throw ConfigError((where.empty() ? "" : where + "/") + pending_key, "a list is not a parameter value");
      }
      case YAML_SCALAR_EVENT: {
        std::string value(reinterpret_cast<const char*>(ev.data.scalar.value), ev.data.scalar.length);
        if (expecting_key.empty()) {
          if (!value.empty()) throw ConfigError(origin, "the document is not a mapping");
          break;  // an empty document
        }
        if (expecting_key.back()) {
          pending_key = value;
          expecting_key.back() = false;
        } else {
          std::string where = here();
          std::string name = (where.empty() ? "" : where + "/") + pending_key;
          bool plain = ev.data.scalar.style == YAML_PLAIN_SCALAR_STYLE;
          if (plain && (value.empty() || value == "~" || value == "null"))
            throw ConfigError(name, "has no value");
          out[name] = value;
          expecting_key.back() = true;
        }
        break;
      }
      case YAML_ALIAS_EVENT:
        throw ConfigError(origin, "YAML aliases are not supported");
      default:
        break;
    }
  }
  return out;
}

}  // namespace

std::map<std::string, std::string> readYamlString(const std::string& text) { return parseYaml(text, "<yaml>"); }

std::map<std::string, std::string> readYamlFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "cannot open the file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseYaml(ss.str(), path);
}

Config loadConfigFile(const std::string& path, const Config& base) {
  Config c = base;
  applyParams(c, readYamlFile(path));
  return c;
}

std::string describe(const Config& config) {
  std::ostringstream os;
  for (const auto& e : table()) os << e.info.name << ": " << e.get(config) << "\n";
  return os.str();
}

}  // namespace orchard_pcp
