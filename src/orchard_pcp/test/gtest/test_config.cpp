// Parameter validation, the YAML loader and the agreement of config/pcp.yaml with the struct.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "orchard_pcp/config.h"

using namespace orchard_pcp;

namespace {

std::string refusedField(const std::map<std::string, std::string>& values) {
  Config c;
  try {
    applyParams(c, values);
  } catch (const ConfigError& e) {
    return e.field();
  }
  return "";
}

}  // namespace

TEST(Config, DefaultsAreThePapers) {
  const Config c;
  EXPECT_NO_THROW(validate(c));
  EXPECT_EQ(c.outliers.mean_k, 50);
  EXPECT_DOUBLE_EQ(c.outliers.stddev_mul, 1.0);
  EXPECT_DOUBLE_EQ(c.cluster.tolerance, 0.10);
  EXPECT_EQ(c.checks.min_points, 250);
  EXPECT_DOUBLE_EQ(c.checks.boundary_margin, 0.05);
  EXPECT_DOUBLE_EQ(c.checks.min_height, 1.25);
  EXPECT_TRUE(c.checks.taller_than_wide);
  EXPECT_DOUBLE_EQ(c.height.offset, 0.30);
  EXPECT_EQ(c.order, Order::kPaper);
  EXPECT_EQ(c.height.axis, HeightAxis::kCameraY);
  EXPECT_NO_THROW(validate(Config::fast()));
}

TEST(Config, OutOfRangeValuesAreRefusedWithTheirName) {
  EXPECT_EQ(refusedField({{"outliers/mean_k", "0"}}), "outliers/mean_k");
  EXPECT_EQ(refusedField({{"voxel/leaf_size", "-0.01"}}), "voxel/leaf_size");
  EXPECT_EQ(refusedField({{"cluster/tolerance", "0"}}), "cluster/tolerance");
  EXPECT_EQ(refusedField({{"checks/min_height", "nan"}}), "checks/min_height");
  EXPECT_EQ(refusedField({{"roi/half_angle_x_deg", "90"}}), "roi/half_angle_x_deg");
  EXPECT_EQ(refusedField({{"roi/z_min", "3"}, {"roi/z_max", "2"}}), "roi/z_max");
  EXPECT_EQ(refusedField({{"ground/probability", "1"}}), "ground/probability");
  EXPECT_EQ(refusedField({{"mls/impl", "fast"}, {"mls/polynomial_order", "3"}}), "mls/polynomial_order");
  Config c;
  try {
    applyParams(c, {{"outliers/mean_k", "5000"}});
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("[1, 1000]"), std::string::npos) << e.what();
  }
}

TEST(Config, UnknownKeysAndBadTypesAreRefused) {
  EXPECT_EQ(refusedField({{"outliers/meank", "50"}}), "outliers/meank");
  EXPECT_EQ(refusedField({{"outliers/mean_k", "fifty"}}), "outliers/mean_k");
  EXPECT_EQ(refusedField({{"outliers/mean_k", "50.5"}}), "outliers/mean_k");
  EXPECT_EQ(refusedField({{"checks/taller_than_wide", "maybe"}}), "checks/taller_than_wide");
  EXPECT_EQ(refusedField({{"height/axis", "z"}}), "height/axis");
  EXPECT_EQ(refusedField({{"outliers/mean_k", "50.0"}}), "");  // integral float from a launch file
}

TEST(Config, ApplyIsAllOrNothing) {
  Config c;
  EXPECT_THROW(applyParams(c, {{"outliers/mean_k", "30"}, {"cluster/tolerance", "-1"}}), ConfigError);
  EXPECT_EQ(c.outliers.mean_k, 50);
}

TEST(Config, EveryParameterRoundTrips) {
  Config c;
  for (const auto& p : parameterTable()) {
    const std::string v = getParam(c, p.name);
    EXPECT_NO_THROW(setParam(c, p.name, v)) << p.name;
    EXPECT_EQ(getParam(c, p.name), v) << p.name;
    EXPECT_FALSE(p.doc.empty()) << p.name;
  }
}

TEST(Yaml, NestedMappingsFlatten) {
  const auto m = readYamlString("order: crop_first\nvoxel:\n  leaf_size: 0.03  # comment\n  enabled: false\n"
                                "outliers: {mean_k: 20}\n");
  EXPECT_EQ(m.at("order"), "crop_first");
  EXPECT_EQ(m.at("voxel/leaf_size"), "0.03");
  EXPECT_EQ(m.at("voxel/enabled"), "false");
  EXPECT_EQ(m.at("outliers/mean_k"), "20");
  Config c;
  applyParams(c, m);
  EXPECT_EQ(c.order, Order::kCropFirst);
  EXPECT_DOUBLE_EQ(c.voxel.leaf_size, 0.03);
  EXPECT_FALSE(c.voxel.enabled);
  EXPECT_EQ(c.outliers.mean_k, 20);
}

TEST(Yaml, ErrorsNameTheProblem) {
  EXPECT_THROW(readYamlString("voxel: [1, 2]\n"), ConfigError);
  EXPECT_THROW(readYamlString("voxel:\n  leaf_size:\n"), ConfigError);
  EXPECT_THROW(readYamlString("a: b: c\n"), ConfigError);
  EXPECT_THROW(readYamlFile("/nonexistent/pcp.yaml"), ConfigError);
  EXPECT_TRUE(readYamlString("").empty());
}

// One default per parameter: config/pcp.yaml, the struct (STYLE.md 6).
TEST(ConfigFile, MatchesDefaults) {
  const auto m = readYamlFile(ORCHARD_PCP_CONFIG);
  const Config defaults;
  std::size_t n = 0;
  for (const auto& p : parameterTable()) {
    ASSERT_TRUE(m.count(p.name)) << p.name << " missing from config/pcp.yaml";
    Config c;
    setParam(c, p.name, m.at(p.name));
    EXPECT_EQ(getParam(c, p.name), getParam(defaults, p.name)) << p.name;
    ++n;
  }
  EXPECT_EQ(m.size(), n) << "config/pcp.yaml has keys that are no parameter";
  EXPECT_NO_THROW(loadConfigFile(ORCHARD_PCP_CONFIG));
}

// config/pcp_fast.yaml over config/pcp.yaml is Config::fast().
TEST(ConfigFile, FastOverlayIsConfigFast) {
  const Config overlay = loadConfigFile(ORCHARD_PCP_FAST_CONFIG, loadConfigFile(ORCHARD_PCP_CONFIG));
  const Config fast = Config::fast();
  for (const auto& p : parameterTable()) EXPECT_EQ(getParam(overlay, p.name), getParam(fast, p.name)) << p.name;
}

// The orchard configurations (perception.launch's season overlays) load over the paper's and the
// fast configuration, and leave the paper's stages and checks in place.
TEST(ConfigFile, TrunkOverlayWidensTheRoiToTheImageAndKeepsTheOrchardChoices) {
  const std::string path = std::string(ORCHARD_PCP_CONFIG_DIR) + "/pcp_trunks.yaml";
  for (const Config& c : {loadConfigFile(path, loadConfigFile(ORCHARD_PCP_CONFIG)), loadConfigFile(path, Config::fast())}) {
    EXPECT_DOUBLE_EQ(c.roi.half_angle_x_deg, 43.5);
    EXPECT_DOUBLE_EQ(c.ground.clearance, 0.15);
    EXPECT_FALSE(c.outliers.enabled);
    EXPECT_TRUE(c.measure.trunk && c.measure.trunk_views);
    EXPECT_EQ(getParam(c, "height/reference"), "plane");
  }
}

TEST(ConfigFile, SeasonOverlaysLoadOverBothConfigurations) {
  for (const char* season : {"leafy", "leafless"}) {
    const std::string path = std::string(ORCHARD_PCP_CONFIG_DIR) + "/pcp_" + season + ".yaml";
    const Config paper = loadConfigFile(path, loadConfigFile(ORCHARD_PCP_CONFIG));
    const Config fast = loadConfigFile(path, Config::fast());
    for (const Config& c : {paper, fast}) {
      EXPECT_FALSE(c.outliers.enabled) << season;
      EXPECT_EQ(getParam(c, "height/reference"), "plane") << season;
      EXPECT_TRUE(c.mls.enabled && c.ground.enabled) << season;
      EXPECT_EQ(c.checks.min_points, 250) << season;
      EXPECT_DOUBLE_EQ(c.ground.clearance, 0.15) << season;
    }
    EXPECT_EQ(getParam(fast, "cluster/search"), "grid") << season;
  }
}
