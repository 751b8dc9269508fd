// Parameters of the point cloud pipeline (the paper's section 6, figure 6), with the paper's
// values as defaults, a validation that names the bad field and its range, and loaders from
// YAML (config/pcp.yaml) and from any flat "section/key" -> text map (ROS parameters).
//
// ROS-free: this header and its implementation never include ROS.
#pragma once

#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace orchard_pcp {

// A bad parameter: `field` is its full name ("outliers/mean_k"), `what()` says why and the range.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& field, const std::string& message)
      : std::runtime_error(field + ": " + message), field_(field) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

// Stage order. kPaper: NaN removal, voxel grid, ROI crop, ... exactly as figure 6.
// kCropFirst: NaN removal and the ROI crop (grown by two voxel diagonals) in one pass, then the
// voxel grid and the exact crop: the same voxels and centroids as kPaper, from ~3x fewer points.
enum class Order { kPaper, kCropFirst };
// Which implementation computes a stage. kPcl: the PCL class the paper used. kFast: this
// package's implementation (stages.h says for each what it guarantees: the same voxels, the
// same outlier statistic, a cheaper MLS, RANSAC scored on a subsample).
enum class Impl { kPcl, kFast };
// Neighbour search of PCL's Euclidean clustering: PCL's default k-d tree returns sorted
// neighbours; unsorted gives the same clusters faster; grid is a union-find over a 3D grid
// (exactly the same clusters, the connected components of the tolerance graph).
enum class ClusterSearch { kKdTreeSorted, kKdTreeUnsorted, kGrid };
enum class RoiShape { kFrustum, kBox };
enum class HeightAxis { kCameraY, kGravity };
// kOffset: max - min along the height axis + height/offset (the paper, sec. 6);
// kPlane: top above the RANSAC ground plane at the stem; kLocal: top above the median of the
// ground points within ground_radius of the stem (falls back to the plane).
enum class HeightReference { kOffset, kPlane, kLocal };
// Crown width (beyond the paper): twice the widest reach from the stem axis, across the view (the
// silhouette one side shows) or horizontally in any direction (the visible near side's depth too,
// as orchard_sim's truth measures it).
enum class CrownReach { kAcross, kHorizontal };

struct VoxelConfig {
  bool enabled = true;
  double leaf_size = 0.02;         // m; the paper gives no value (chosen on a tuning world, README)
  Impl impl = Impl::kPcl;
};

struct RoiConfig {
  RoiShape shape = RoiShape::kFrustum;
  // Frustum around the optical axis (sec. 6: "the ROI is placed around the center").
  double half_angle_x_deg = 25.0;  // left/right of the optical axis
  double half_angle_y_deg = 29.0;  // above/below: the D435i depth stream's +-29 deg, so a tree cut
                                   // by the image edge is partial and tall trees fit (sec. 9)
  double z_min = 0.2;              // m along the optical axis
  double z_max = 3.5;              // m; beyond the D435i's 3 m range: no boundary there
  // Box (shape: box), optical frame, m.
  double x_min = -1.0, x_max = 1.0;
  double y_min = -2.0, y_max = 2.0;
  double box_z_min = 0.2, box_z_max = 3.5;
};

struct OutlierConfig {
  bool enabled = true;
  int mean_k = 50;                 // neighbours for the mean distance (sec. 6)
  double stddev_mul = 1.0;         // points beyond mean + 1 std are outliers (sec. 6)
  Impl impl = Impl::kPcl;
};

struct MlsConfig {
  bool enabled = true;
  double search_radius = 0.05;     // m; the paper gives no value (2.5 leaf sizes)
  int polynomial_order = 2;        // PCL's default
  Impl impl = Impl::kPcl;
};

struct GroundConfig {
  bool enabled = true;
  double distance_threshold = 0.05;  // m, RANSAC inlier distance (the paper gives no value)
  int max_iterations = 1000;
  double probability = 0.99;
  int min_inliers = 100;           // fewer: no ground plane, nothing removed
  double max_tilt_deg = 45.0;      // a plane tilted more from up is no ground (a wall of trees when
                                   // the ground is out of view): nothing removed, with a warning
  double clearance = 0.0;          // m: points less than this above the plane go too (a drip line, clods,
                                   // grass tufts that would join the stems of a row); 0 = paper
  Impl impl = Impl::kPcl;
};

struct ClusterConfig {
  double tolerance = 0.10;         // m (sec. 6)
  ClusterSearch search = ClusterSearch::kKdTreeSorted;
  bool merge_stacked = false;      // beyond the paper: join a tree's clusters split in height
  double merge_gap = 0.30;         // m: stacked clusters this close in height and depth are one tree
};

struct CheckConfig {
  int min_points = 250;            // sec. 6
  double boundary_margin = 0.05;   // m to the ROI boundary: closer = partial (sec. 6)
  double min_height = 1.25;        // m (sec. 6)
  bool taller_than_wide = true;    // sec. 6
};

struct HeightConfig {
  double offset = 0.30;            // m added to max - min (sec. 6)
  HeightAxis axis = HeightAxis::kCameraY;
  double pitch_deg = 0.0;          // camera pitch (+ = down) when no pose is given (gravity axis)
  HeightReference reference = HeightReference::kOffset;
  double ground_radius = 0.5;      // m, local ground: ground points this close to the stem
  int ground_min_points = 20;      // local ground needs this many, else the plane
};

struct MeasureConfig {
  bool trunk = true;
  double trunk_height = 0.30;      // m above the ground (orchard_msgs/Tree.trunk_diameter)
  double trunk_band = 0.10;        // m, slice thickness
  double trunk_gap = 0.03;         // m, a gap this wide splits the slice (vegetation)
  int trunk_min_points = 5;
  int trunk_bands = 7;             // bands half a trunk_band apart, from trunk_height up the stem
  double trunk_agreement = 0.10;   // relative: a band this close to the bands' median is the stem
  bool crown = true;
  CrownReach crown_reach = CrownReach::kHorizontal;
  double stem_depth = 0.30;        // m of the cluster's bottom that locate the stem
  // Beyond the paper: the stem of a cluster not seen whole (partial, too short or wide, too few
  // points for a tree) is measured too where its base reaches the ground and its bands are in
  // view: a close view of a trunk gives a diameter without the tree's height.
  bool trunk_views = true;
  int trunk_view_min_points = 60;  // a smaller cluster is noise, not a stem
};

struct Config {
  Order order = Order::kPaper;
  // m: points farther from the camera are dropped with the NaNs, before the voxel grid (the
  // D435i's depth is no data beyond ~10 m; saturated pixels read 65.535 m).
  double range_max = 10.0;
  VoxelConfig voxel;
  RoiConfig roi;
  OutlierConfig outliers;
  MlsConfig mls;
  GroundConfig ground;
  ClusterConfig cluster;
  CheckConfig checks;
  HeightConfig height;
  MeasureConfig measure;

  // The project's fast configuration (bench_pcp): crop first, grid implementations.
  static Config fast();
};

// One parameter of the table every loader, validator and printer uses.
struct ParamInfo {
  std::string name;       // "section/key"
  std::string type;       // "double", "int", "bool", or "a|b|c" for a choice
  std::string range;      // human readable, e.g. "(0, 1]"
  std::string doc;        // meaning, unit and the paper's section
};

// Every parameter, in the order of config/pcp.yaml.
std::vector<ParamInfo> parameterTable();

// Throws ConfigError naming the first bad field and its range.
void validate(const Config& config);

// Current value of a parameter as text ("0.1", "true", "paper"); throws ConfigError if unknown.
std::string getParam(const Config& config, const std::string& name);
// Sets one parameter from text; throws ConfigError if the name is unknown or the text does not
// parse as its type (the range is checked by validate()).
void setParam(Config& config, const std::string& name, const std::string& value);

// Applies a flat map of "section/key" -> text (unknown keys refused), then validates.
void applyParams(Config& config, const std::map<std::string, std::string>& values);

// Reads a YAML file of nested mappings (config/pcp.yaml) into a flat "section/key" -> text map;
// throws ConfigError("<file>", ...) on a syntax error or a non-scalar leaf.
std::map<std::string, std::string> readYamlFile(const std::string& path);
std::map<std::string, std::string> readYamlString(const std::string& text);

// Config from a YAML file: defaults, overridden by the file, validated.
Config loadConfigFile(const std::string& path, const Config& base = Config());

// "section/key: value" lines of the whole configuration (logged once at start).
std::string describe(const Config& config);

}  // namespace orchard_pcp
