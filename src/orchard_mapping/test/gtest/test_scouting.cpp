// Scouting waypoints: eq. 1, the grid, the boustrophedon order, invalid inputs (paper sec. 4.1).
#include <gtest/gtest.h>

#include <cmath>

#include "orchard_mapping/scouting.h"

using namespace orchard_mapping;

namespace
{
ScoutingField field(double length, double width, double tallest)
{
  ScoutingField f;
  f.length = length;
  f.width = width;
  f.tallest_tree = tallest;
  return f;
}
}  // namespace

TEST(StepLength, PaperDefaultsGiveTanOfHalfFov)
{
  // 87 deg FoV, 0.5 m above the tallest tree, camera straight down: SL = 2 tan(43.5) 0.5.
  EXPECT_NEAR(stepLength(87.0, 90.0, 3.5, 3.0), 2.0 * std::tan(43.5 * M_PI / 180.0) * 0.5, 1e-12);
  EXPECT_NEAR(stepLength(87.0, 90.0, 3.5, 3.0), 0.948965, 1e-6);
}

TEST(StepLength, ScalesWithClearanceAndGimbal)
{
  EXPECT_NEAR(stepLength(90.0, 90.0, 4.0, 3.0), 2.0, 1e-12);           // tan 45 = 1
  EXPECT_NEAR(stepLength(90.0, 30.0, 4.0, 3.0), 4.0, 1e-12);           // / sin 30
  EXPECT_NEAR(stepLength(60.0, 90.0, 5.0, 2.0), 6.0 * std::tan(M_PI / 6.0), 1e-12);
}

TEST(PlanScouting, GridCoversTheFieldLineByLine)
{
  ScoutingConfig config;  // paper defaults
  ScoutingPlan plan;
  ASSERT_EQ(planScouting(field(7.5, 12.0, 3.0), config, &plan), "");
  const double sl = plan.step_length;
  EXPECT_NEAR(sl, 0.948965, 1e-6);
  EXPECT_NEAR(plan.altitude, 3.5, 1e-12);
  // Lines run along the longer side (12 m along y): ceil(12 / SL) = 13 per line, ceil(7.5 / SL) = 8 lines.
  EXPECT_FALSE(plan.lines_along_x);
  EXPECT_EQ(plan.per_line, 13u);
  EXPECT_EQ(plan.lines, 8u);
  ASSERT_EQ(plan.waypoints.size(), 104u);
  // Footprints SL wide cover the field: first and last positions within SL / 2 of the borders.
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  for (const auto& w : plan.waypoints)
  {
    xmin = std::min(xmin, w.x);
    xmax = std::max(xmax, w.x);
    ymin = std::min(ymin, w.y);
    ymax = std::max(ymax, w.y);
    EXPECT_DOUBLE_EQ(w.z, 3.5);
    EXPECT_NEAR(w.gimbal_pitch, M_PI / 2.0, 1e-12);
  }
  EXPECT_LE(xmin - sl / 2.0, 0.0 + 1e-9);
  EXPECT_GE(xmax + sl / 2.0, 7.5 - 1e-9);
  EXPECT_LE(ymin - sl / 2.0, 0.0 + 1e-9);
  EXPECT_GE(ymax + sl / 2.0, 12.0 - 1e-9);
  EXPECT_NEAR((xmin + xmax) / 2.0, 3.75, 1e-9);  // centred
  // Boustrophedon: consecutive waypoints SL apart, the order alternates line by line.
  for (std::size_t i = 1; i < plan.waypoints.size(); ++i)
  {
    const double d = std::hypot(plan.waypoints[i].x - plan.waypoints[i - 1].x,
                                plan.waypoints[i].y - plan.waypoints[i - 1].y);
    EXPECT_NEAR(d, sl, 1e-9) << "step " << i;
  }
  EXPECT_GT(plan.waypoints[12].y, plan.waypoints[0].y);   // line 0 flies +y
  EXPECT_LT(plan.waypoints[25].y, plan.waypoints[13].y);  // line 1 flies -y
  EXPECT_NEAR(plan.waypoints[0].yaw, M_PI / 2.0, 1e-12);
  EXPECT_NEAR(plan.waypoints[13].yaw, -M_PI / 2.0, 1e-12);
  // Distance-optimal on a grid: every hop one SL, so the length is SL * (n - 1).
  EXPECT_NEAR(plan.path_length, sl * 103.0, 1e-9);
  EXPECT_NEAR(pathLength(plan.waypoints), plan.path_length, 1e-12);
}

TEST(PlanScouting, MarginGrowsTheField)
{
  ScoutingConfig config;
  config.fov_horizontal_deg = 90.0;  // SL = 2 * clearance = 1 m
  ScoutingPlan plan;
  ASSERT_EQ(planScouting(field(4.0, 2.0, 1.0), config, &plan), "");
  EXPECT_TRUE(plan.lines_along_x);
  EXPECT_EQ(plan.per_line, 4u);
  EXPECT_EQ(plan.lines, 2u);
  config.margin = 1.0;
  ASSERT_EQ(planScouting(field(4.0, 2.0, 1.0), config, &plan), "");
  EXPECT_EQ(plan.per_line, 6u);
  EXPECT_EQ(plan.lines, 4u);
  EXPECT_NEAR(plan.waypoints.front().x, -0.5, 1e-9);
  EXPECT_NEAR(plan.waypoints.front().y, -0.5, 1e-9);
}

TEST(PlanScouting, FieldSmallerThanOneFootprintGivesOneWaypoint)
{
  ScoutingPlan plan;
  ASSERT_EQ(planScouting(field(0.1, 0.1, 2.0), ScoutingConfig(), &plan), "");
  ASSERT_EQ(plan.waypoints.size(), 1u);
  EXPECT_NEAR(plan.waypoints[0].x, 0.05, 1e-12);
  EXPECT_DOUBLE_EQ(plan.path_length, 0.0);
}

TEST(PlanScouting, InvalidInputsAreRefusedWithTheFieldName)
{
  ScoutingPlan plan;
  const ScoutingField ok = field(10.0, 10.0, 3.0);
  auto refused = [&](ScoutingConfig c, const ScoutingField& f, const std::string& name) {
    const std::string e = planScouting(f, c, &plan);
    EXPECT_NE(e.find(name), std::string::npos) << "message: '" << e << "'";
  };
  ScoutingConfig c;
  c.fov_horizontal_deg = 180.0;
  refused(c, ok, "fov_horizontal_deg");
  c.fov_horizontal_deg = 200.0;
  refused(c, ok, "fov_horizontal_deg");
  c.fov_horizontal_deg = 0.0;
  refused(c, ok, "fov_horizontal_deg");
  c.fov_horizontal_deg = -10.0;
  refused(c, ok, "fov_horizontal_deg");
  c.fov_horizontal_deg = std::nan("");
  refused(c, ok, "fov_horizontal_deg");
  c = ScoutingConfig();
  c.gimbal_angle_deg = 0.0;
  refused(c, ok, "gimbal_angle_deg");
  c.gimbal_angle_deg = -5.0;
  refused(c, ok, "gimbal_angle_deg");
  c.gimbal_angle_deg = 90.5;
  refused(c, ok, "gimbal_angle_deg");
  c = ScoutingConfig();
  c.clearance = 0.0;
  refused(c, ok, "clearance");
  c.clearance = -0.5;
  refused(c, ok, "clearance");
  c = ScoutingConfig();
  c.margin = -1.0;
  refused(c, ok, "margin");
  refused(ScoutingConfig(), field(0.0, 10.0, 3.0), "field_length");
  refused(ScoutingConfig(), field(10.0, 0.0, 3.0), "field_width");
  refused(ScoutingConfig(), field(-1.0, 10.0, 3.0), "empty field");
  refused(ScoutingConfig(), field(10.0, 10.0, -1.0), "tallest_tree");
  // Valid ranges' edges are accepted.
  c = ScoutingConfig();
  c.gimbal_angle_deg = 90.0;
  EXPECT_EQ(planScouting(ok, c, &plan), "");
}

TEST(PlanScouting, TinyStepIsRefusedNotLoopedOn)
{
  ScoutingConfig c;
  c.fov_horizontal_deg = 1e-7;  // valid, but SL ~ 1e-9 m
  ScoutingPlan plan;
  const std::string e = planScouting(field(100.0, 100.0, 3.0), c, &plan);
  EXPECT_NE(e.find("max_waypoints"), std::string::npos) << e;
}

TEST(PlanScouting, ToMapRotatesAndShifts)
{
  ScoutingConfig config;
  config.fov_horizontal_deg = 90.0;
  ScoutingPlan plan;
  ASSERT_EQ(planScouting(field(2.0, 1.0, 1.0), config, &plan), "");
  FieldPose pose;
  pose.x = 10.0;
  pose.y = 5.0;
  pose.yaw = M_PI / 2.0;
  const auto map = toMap(plan.waypoints, pose);
  ASSERT_EQ(map.size(), 2u);
  // field (0.5, 0.5) -> map (10 - 0.5, 5 + 0.5); heading +x -> +y.
  EXPECT_NEAR(map[0].x, 9.5, 1e-12);
  EXPECT_NEAR(map[0].y, 5.5, 1e-12);
  EXPECT_NEAR(map[0].yaw, M_PI / 2.0, 1e-12);
  EXPECT_NEAR(pathLength(map), plan.path_length, 1e-12);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
