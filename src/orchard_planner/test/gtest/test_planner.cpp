// Planner: the "Done means" (straight line, wall with a gap, start in collision, goal out
// of bounds, every path collision-free under a dense brute-force re-check) and the failure
// statuses.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "brute_force.h"
#include "orchard_planner/planner.h"
#include "orchard_planner/reference_path.h"
#include "orchard_planner/synthetic_map.h"

namespace orchard_planner
{
namespace
{
/// A 10 x 10 m ground plane (occupied, z in [-res, 0]): free space above it.
std::unique_ptr<octomap::OcTree> groundOnly(double res = 0.1)
{
  std::unique_ptr<octomap::OcTree> tree(new octomap::OcTree(res));
  addBox(tree.get(), Vec3{ 0.0, 0.0, -res }, Vec3{ 10.0, 10.0, 0.0 }, true);
  return tree;
}

/// Ground plus a wall at x = 5 across the whole map, up to 4 m, with a 1.2 m x 1.2 m window
/// at y [4.4, 5.6], z [1.0, 2.2].
std::unique_ptr<octomap::OcTree> wallWithGap()
{
  std::unique_ptr<octomap::OcTree> tree = groundOnly();
  addBox(tree.get(), Vec3{ 4.9, 0.0, 0.0 }, Vec3{ 5.1, 10.0, 4.0 }, true);
  addBox(tree.get(), Vec3{ 4.9, 4.4, 1.0 }, Vec3{ 5.1, 5.6, 2.2 }, false);
  return tree;
}

PlannerConfig testConfig()
{
  PlannerConfig c;
  c.altitude_min = 0.5;
  c.altitude_max = 3.5;
  c.bounds_margin = 0.0;
  return c;
}

/// Every planner, and RRTConnect once more without the clearance grid (OMPL alone).
struct Case
{
  std::string planner;
  double grid_cell;
  std::string label() const { return planner + (grid_cell > 0.0 ? "" : " (no grid)"); }
};
std::vector<Case> everyPlanner()
{
  std::vector<Case> cases = { Case{ "RRTConnect", PlannerConfig().grid_cell } };
  for (const std::string& name : plannerNames())
    cases.push_back(Case{ name, 0.0 });
  return cases;
}

double straight(const Pose& a, const Pose& b)
{
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
}

void expectWellFormed(const PlanResult& r, const Pose& start, const Pose& goal, double step)
{
  ASSERT_GE(r.path.size(), 2u);
  EXPECT_NEAR(r.path.front().x, start.x, 1e-9);
  EXPECT_NEAR(r.path.front().y, start.y, 1e-9);
  EXPECT_NEAR(r.path.front().z, start.z, 1e-9);
  EXPECT_NEAR(r.path.back().x, goal.x, 1e-9);
  EXPECT_NEAR(r.path.back().y, goal.y, 1e-9);
  EXPECT_NEAR(r.path.back().z, goal.z, 1e-9);
  EXPECT_NEAR(r.path.front().yaw, std::atan2(std::sin(start.yaw), std::cos(start.yaw)), 1e-9);
  EXPECT_NEAR(r.path.back().yaw, std::atan2(std::sin(goal.yaw), std::cos(goal.yaw)), 1e-9);
  for (std::size_t i = 1; i < r.path.size(); ++i)
    EXPECT_LE(straight(r.path[i - 1], r.path[i]), step + 1e-9);
  EXPECT_NEAR(r.length, pathLength(r.path), 1e-9);
  EXPECT_GE(r.length, straight(start, goal) - 1e-9);
}
}  // namespace

TEST(PlannerConfig, ValidationNamesTheField)
{
  EXPECT_EQ(PlannerConfig().validate(), "");
  PlannerConfig c;
  c.drone_radius = -0.1;
  EXPECT_NE(c.validate().find("drone_radius"), std::string::npos);
  c = PlannerConfig();
  c.planner = "PRM";
  EXPECT_NE(c.validate().find("planner"), std::string::npos);
  c = PlannerConfig();
  c.altitude_max = c.altitude_min;
  EXPECT_NE(c.validate().find("altitude_max"), std::string::npos);
  c = PlannerConfig();
  c.motion_check_fraction = 0.6;
  EXPECT_NE(c.validate().find("motion_check_fraction"), std::string::npos);
  c = PlannerConfig();
  c.time_limit = std::nan("");
  EXPECT_NE(c.validate().find("time_limit"), std::string::npos);
  c = PlannerConfig();
  c.local_margin = -1.0;
  EXPECT_NE(c.validate().find("local_margin"), std::string::npos);
  c = PlannerConfig();
  c.attempts = 0;
  EXPECT_NE(c.validate().find("attempts"), std::string::npos);
  c = PlannerConfig();
  c.interpolation_step = 0.0;
  EXPECT_NE(c.validate().find("interpolation_step"), std::string::npos);
  EXPECT_THROW(Planner{ c }, std::invalid_argument);
}

TEST(InterpolatePath, StepsAndYaw)
{
  const std::vector<Pose> p = interpolatePath({ Vec3{ 0, 0, 1 }, Vec3{ 1, 0, 1 }, Vec3{ 1, 1, 1 } }, 0.3, 3.0, -3.0);
  ASSERT_EQ(p.size(), 9u);  // 4 steps per 1 m segment, plus the first vertex
  EXPECT_NEAR(p[4].x, 1.0, 1e-12);
  EXPECT_NEAR(p[4].y, 0.0, 1e-12);
  // 3.0 -> -3.0 the short way round (through pi), half way at the middle vertex.
  const double turn = std::atan2(std::sin(-6.0), std::cos(-6.0));
  EXPECT_NEAR(p[4].yaw, std::atan2(std::sin(3.0 + 0.5 * turn), std::cos(3.0 + 0.5 * turn)), 1e-9);
  EXPECT_NEAR(p.back().yaw, -3.0, 1e-12);
}

TEST(Planner, NoMapIsReported)
{
  Planner planner(testConfig());
  EXPECT_FALSE(planner.hasMap());
  const PlanResult r = planner.plan(Pose{ 1, 1, 1, 0 }, Pose{ 2, 2, 1, 0 });
  EXPECT_EQ(r.status, PlanStatus::NO_MAP);
  EXPECT_FALSE(r.message.empty());
}

// Done means: a straight line in free space within 1 % of the straight-line length, for every
// planner, without the direct shortcut (and exactly with it).
TEST(Planner, StraightLineInFreeSpace)
{
  std::unique_ptr<octomap::OcTree> map = groundOnly();
  const Pose start{ 1.0, 1.0, 1.0, 0.0 }, goal{ 9.0, 8.0, 2.5, 1.0 };
  for (const Case& c : everyPlanner())
  {
    PlannerConfig config = testConfig();
    config.try_direct = false;
    config.planner = c.planner;
    config.grid_cell = c.grid_cell;
    config.time_limit = c.planner == "RRTConnect" ? 1.0 : 0.3;
    Planner planner(config);
    ASSERT_EQ(planner.setMap(*map), "");
    const PlanResult r = planner.plan(start, goal);
    ASSERT_TRUE(r.ok()) << c.label() << ": " << r.message;
    EXPECT_EQ(r.planner, c.grid_cell > 0.0 ? "grid" : c.planner);
    EXPECT_LE(r.length, 1.01 * straight(start, goal)) << c.label();
    expectWellFormed(r, start, goal, config.interpolation_step);
    EXPECT_TRUE(test::pathClear(*map, r.path, config.collisionRadius(), 0.05)) << c.label();
  }
  Planner direct(testConfig());
  ASSERT_EQ(direct.setMap(*map), "");
  const PlanResult r = direct.plan(start, goal);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.planner, "direct");
  EXPECT_NEAR(r.length, straight(start, goal), 1e-9);
}

// Done means: a wall with a gap is passed through the gap.
TEST(Planner, WallWithGapIsPassedThroughTheGap)
{
  std::unique_ptr<octomap::OcTree> map = wallWithGap();
  const Pose start{ 2.0, 2.0, 1.5, 0.0 }, goal{ 8.0, 8.0, 1.5, 0.0 };
  for (const Case& c : everyPlanner())
  {
    const std::string name = c.label();
    PlannerConfig config = testConfig();
    config.planner = c.planner;
    config.grid_cell = c.grid_cell;
    config.time_limit = 2.0;  // the optimising planners use all of it; generous for loaded machines
    Planner planner(config);
    ASSERT_EQ(planner.setMap(*map), "");
    const PlanResult r = planner.plan(start, goal);
    ASSERT_TRUE(r.ok()) << name << ": " << r.message;
    expectWellFormed(r, start, goal, config.interpolation_step);
    EXPECT_TRUE(test::pathClear(*map, r.path, config.collisionRadius(), 0.02)) << name;
    // Where the path crosses the wall's plane it is inside the window.
    bool crossed = false;
    for (std::size_t i = 1; i < r.path.size(); ++i)
    {
      const Pose &a = r.path[i - 1], &b = r.path[i];
      if ((a.x - 5.0) * (b.x - 5.0) > 0.0)
        continue;
      const double t = (a.x == b.x) ? 0.0 : (5.0 - a.x) / (b.x - a.x);
      const double y = a.y + t * (b.y - a.y), z = a.z + t * (b.z - a.z);
      EXPECT_GT(y, 4.4 + config.collisionRadius() - 1e-6) << name;
      EXPECT_LT(y, 5.6 - config.collisionRadius() + 1e-6) << name;
      EXPECT_GT(z, 1.0 + config.collisionRadius() - 1e-6) << name;
      EXPECT_LT(z, 2.2 - config.collisionRadius() + 1e-6) << name;
      crossed = true;
    }
    EXPECT_TRUE(crossed) << name;
    // A detour: longer than the straight line, shorter than going far out of the way.
    EXPECT_GT(r.length, straight(start, goal));
    EXPECT_LT(r.length, 1.5 * straight(start, goal)) << name;
  }
}

// Done means: a segment that grazes an obstacle between the check's sample points is refused.
// The line passes a voxel's vertical edge at its closest 0.5 mm inside the collision radius,
// halfway between two of the check's points (2.04 m at a 0.05 m step: 41 pieces, the closest
// approach in the middle of the 21st), where both of those points are clear.
TEST(Planner, CheckPathCatchesAGrazeBetweenSamples)
{
  std::unique_ptr<octomap::OcTree> map(new octomap::OcTree(0.1));
  addBox(map.get(), Vec3{ 0.0, 0.0, -0.1 }, Vec3{ 0.1, 0.1, 0.0 }, true);  // the map's extent
  addBox(map.get(), Vec3{ 9.9, 9.9, 3.9 }, Vec3{ 10.0, 10.0, 4.0 }, true);
  addBox(map.get(), Vec3{ 5.0, 5.0, 1.5 }, Vec3{ 5.1, 5.1, 1.6 }, true);  // the grazed voxel
  PlannerConfig config = testConfig();
  Planner planner(config);
  ASSERT_EQ(planner.setMap(*map), "");
  const double r = config.collisionRadius(), half = 1.02;
  auto line = [&](double closest) {
    const double s = std::sqrt(0.5), ex = 5.1 + closest * s, ey = 5.1 + closest * s;
    return std::vector<Pose>{ Pose{ ex - half * s, ey + half * s, 1.55, 0.0 },
                              Pose{ ex + half * s, ey - half * s, 1.55, 0.0 } };
  };
  std::string why;
  double clearance = 0.0;
  const std::vector<Pose> grazing = line(r - 0.0005);
  ASSERT_TRUE(test::pathClear(*map, { grazing.front() }, r, 1.0));
  EXPECT_FALSE(test::pathClear(*map, grazing, r, 0.001));
  EXPECT_FALSE(planner.checkPath(grazing, &why)) << "a graze between samples was let through";
  EXPECT_NE(why.find("path point"), std::string::npos) << why;
  const std::vector<Pose> clear = line(r + 0.02);
  EXPECT_TRUE(planner.checkPath(clear, &why, &clearance)) << why;
  EXPECT_GT(clearance, r);  // a lower bound of the true closest approach, r + 0.02
  EXPECT_LE(clearance, r + 0.02 + 1e-9);
}

// Done means: start in collision is refused; goal in collision, out of bounds likewise.
TEST(Planner, RefusesInvalidStartAndGoal)
{
  std::unique_ptr<octomap::OcTree> map = wallWithGap();
  Planner planner(testConfig());
  ASSERT_EQ(planner.setMap(*map), "");
  const Pose free_a{ 2.0, 2.0, 1.5, 0.0 }, free_b{ 8.0, 8.0, 1.5, 0.0 };
  const Pose in_wall{ 5.0, 2.0, 1.5, 0.0 }, near_wall{ 4.75, 2.0, 1.5, 0.0 };  // 0.15 m from the wall face

  PlanResult r = planner.plan(in_wall, free_b);
  EXPECT_EQ(r.status, PlanStatus::START_IN_COLLISION);
  EXPECT_NE(r.message.find("start"), std::string::npos) << r.message;
  EXPECT_TRUE(r.path.empty());
  r = planner.plan(near_wall, free_b);
  EXPECT_EQ(r.status, PlanStatus::START_IN_COLLISION) << r.message;
  r = planner.plan(free_a, in_wall);
  EXPECT_EQ(r.status, PlanStatus::GOAL_IN_COLLISION);
  EXPECT_NE(r.message.find("goal"), std::string::npos) << r.message;
  r = planner.plan(free_a, Pose{ 8.0, 8.0, 3.8, 0.0 });  // above altitude_max
  EXPECT_EQ(r.status, PlanStatus::GOAL_OUT_OF_BOUNDS);
  EXPECT_NE(r.message.find("outside"), std::string::npos) << r.message;
  r = planner.plan(free_a, Pose{ 12.0, 8.0, 1.5, 0.0 });  // beyond the map
  EXPECT_EQ(r.status, PlanStatus::GOAL_OUT_OF_BOUNDS);
  r = planner.plan(Pose{ 2.0, 2.0, 0.2, 0.0 }, free_b);  // below altitude_min
  EXPECT_EQ(r.status, PlanStatus::START_OUT_OF_BOUNDS);
  r = planner.plan(free_a, Pose{ 8.0, std::nan(""), 1.5, 0.0 });
  EXPECT_EQ(r.status, PlanStatus::INVALID_REQUEST);
  PlanOptions bad;
  bad.planner = "PRM";
  r = planner.plan(free_a, free_b, bad);
  EXPECT_EQ(r.status, PlanStatus::INVALID_REQUEST);
  EXPECT_NE(r.message.find("PRM"), std::string::npos);
  // A bigger drone: the formerly free start is now in collision (the distance map is rebuilt).
  PlannerConfig big = testConfig();
  big.drone_radius = 0.7;
  ASSERT_EQ(planner.setConfig(big), "");
  r = planner.plan(Pose{ 4.3, 2.0, 1.5, 0.0 }, free_b);
  EXPECT_EQ(r.status, PlanStatus::START_IN_COLLISION) << r.message;
  // Without its copy of the map the planner still plans, and refuses a new collision model.
  planner.releaseMap();
  r = planner.plan(Pose{ 4.3, 2.0, 1.5, 0.0 }, free_b);
  EXPECT_EQ(r.status, PlanStatus::START_IN_COLLISION) << r.message;
  EXPECT_NE(planner.setConfig(testConfig()).find("released"), std::string::npos);
  EXPECT_EQ(planner.config().drone_radius, 0.7);
}

TEST(Planner, SameStartAndGoal)
{
  std::unique_ptr<octomap::OcTree> map = groundOnly();
  Planner planner(testConfig());
  ASSERT_EQ(planner.setMap(*map), "");
  const PlanResult r = planner.plan(Pose{ 3, 3, 1.5, 0.0 }, Pose{ 3, 3, 1.5, 1.5 });
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.length, 0.0);
  EXPECT_NEAR(r.path.back().yaw, 1.5, 1e-12);
}

TEST(Planner, EnclosedGoalTimesOut)
{
  std::unique_ptr<octomap::OcTree> map = groundOnly();
  addBox(map.get(), Vec3{ 5.0, 5.0, 0.0 }, Vec3{ 9.0, 9.0, 4.0 }, true);
  addBox(map.get(), Vec3{ 5.2, 5.2, 0.2 }, Vec3{ 8.8, 8.8, 3.8 }, false);
  PlannerConfig config = testConfig();
  config.time_limit = 0.3;
  Planner planner(config);
  ASSERT_EQ(planner.setMap(*map), "");
  const PlanResult r = planner.plan(Pose{ 2.0, 2.0, 1.5, 0.0 }, Pose{ 7.0, 7.0, 2.0, 0.0 });
  EXPECT_EQ(r.status, PlanStatus::NO_SOLUTION_IN_TIME) << r.message;
  EXPECT_NE(r.message.find("no solution"), std::string::npos) << r.message;
  EXPECT_TRUE(r.path.empty());
  EXPECT_GE(r.planning_time, 0.3 - 0.01);
}

// Done means: every returned path is collision-free when re-checked densely against the map
// (brute force over the octree's voxels, no distance map) with the drone radius (+ margin).
TEST(Planner, EveryPathCollisionFreeOnOrchard)
{
  OrchardSpec spec;
  spec.rows = 3;
  spec.trees_per_row = 4;
  spec.resolution = 0.1;
  spec.seed = 3;
  const Orchard orchard = makeOrchard(spec);
  std::mt19937 rng(17);
  for (const Case& c : everyPlanner())
  {
    const std::string name = c.label();
    PlannerConfig config;
    config.planner = c.planner;
    config.grid_cell = c.grid_cell;
    config.try_direct = false;
    config.time_limit = c.planner == "RRTConnect" ? 1.0 : 0.2;
    Planner planner(config);
    ASSERT_EQ(planner.setMap(*orchard.tree), "");
    const Box3& b = planner.bounds();
    std::uniform_real_distribution<double> ux(b.min.x, b.max.x), uy(b.min.y, b.max.y), uz(0.6, 2.0);
    auto sample = [&]() {
      for (;;)
      {
        const Vec3 p{ ux(rng), uy(rng), uz(rng) };
        if (planner.isValid(p))
          return Pose{ p.x, p.y, p.z, 0.0 };
      }
    };
    const int queries = c.planner == "RRTConnect" ? 12 : 5;
    int solved = 0;
    for (int q = 0; q < queries; ++q)
    {
      const Pose start = sample(), goal = sample();
      const PlanResult r = planner.plan(start, goal);
      if (!r.ok())
      {
        EXPECT_EQ(r.status, PlanStatus::NO_SOLUTION_IN_TIME) << r.message;
        continue;
      }
      ++solved;
      expectWellFormed(r, start, goal, config.interpolation_step);
      double worst = 0.0;
      EXPECT_TRUE(test::pathClear(*orchard.tree, r.path, config.collisionRadius(), 0.05, &worst))
          << name << " query " << q << ": closest approach " << worst;
      EXPECT_GE(r.min_clearance, config.collisionRadius() - 1e-9);
      if (worst < config.collisionRadius() + orchard.tree->getResolution())  // else worst is only a cap
      {
        EXPECT_LE(r.min_clearance, worst + 1e-6);
      }
    }
    EXPECT_GE(solved, queries - 1) << name;
  }
}

// With a tiny cell budget the distance map is coarsened: planning still works, still safe.
TEST(Planner, CoarsenedDistanceMapStaysSafe)
{
  std::unique_ptr<octomap::OcTree> map = wallWithGap();
  PlannerConfig config = testConfig();
  config.max_distance_map_cells = 300000;
  config.time_limit = 2.0;
  Planner planner(config);
  ASSERT_EQ(planner.setMap(*map), "");
  EXPECT_GE(planner.distanceMap().coarsening(), 1);
  EXPECT_LE(planner.checkStep(), 0.5 * planner.distanceMap().resolution() + 1e-12);
  const Pose start{ 2.0, 2.0, 1.5, 0.0 }, goal{ 8.0, 8.0, 1.5, 0.0 };
  const PlanResult r = planner.plan(start, goal);
  if (r.ok())
  {
    EXPECT_TRUE(test::pathClear(*map, r.path, config.collisionRadius(), 0.02));
  }
  else
  {
    EXPECT_EQ(r.status, PlanStatus::NO_SOLUTION_IN_TIME) << r.message;
  }
}

TEST(Planner, UnknownAsOccupiedKeepsToKnownSpace)
{
  // Known free corridor along y = 2 (x 0..10, y 1..3, z 0.5..2.5); the rest is unknown.
  std::unique_ptr<octomap::OcTree> map(new octomap::OcTree(0.1));
  addBox(map.get(), Vec3{ 0.0, 0.0, -0.1 }, Vec3{ 10.0, 10.0, 0.0 }, true);
  addBox(map.get(), Vec3{ 0.0, 1.0, 0.5 }, Vec3{ 10.0, 3.0, 2.5 }, false);
  PlannerConfig config = testConfig();
  config.unknown_as_occupied = true;
  config.altitude_min = 0.9;
  config.altitude_max = 2.1;
  Planner planner(config);
  ASSERT_EQ(planner.setMap(*map), "");
  PlanResult r = planner.plan(Pose{ 1.0, 2.0, 1.5, 0.0 }, Pose{ 9.0, 2.0, 1.5, 0.0 });
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(test::pathClear(*map, r.path, config.collisionRadius(), 0.02, nullptr, true));
  r = planner.plan(Pose{ 1.0, 2.0, 1.5, 0.0 }, Pose{ 9.0, 6.0, 1.5, 0.0 });
  EXPECT_EQ(r.status, PlanStatus::GOAL_IN_COLLISION) << r.message;
  EXPECT_NE(r.message.find("unknown"), std::string::npos) << r.message;
}

// Lane changes on a synthetic orchard (the hops of a tour whose straight line is blocked): the
// default pipeline's paths keep the collision radius (brute force over the octree's voxels) and
// are at most 1.05 x a reference path (A* on a 0.1 m grid, shortcut: a valid path, so an upper
// bound of the shortest); the reference itself is checked for collisions too.
TEST(Planner, LaneChangesClearAndWithinFivePercentOfTheShortest)
{
  OrchardSpec spec;
  spec.rows = 3;
  spec.trees_per_row = 4;
  spec.resolution = 0.1;
  spec.seed = 5;
  const Orchard orchard = makeOrchard(spec);
  const PlannerConfig config;
  Planner planner(config);
  ASSERT_EQ(planner.setMap(*orchard.tree), "");
  ReferencePath reference(planner, 0.1);
  int checked = 0;
  for (const TourWaypoint& from : orchard.collection)
    for (const TourWaypoint& to : orchard.collection)
    {
      if (std::abs(from.lane - to.lane) != 2 || (from.id + to.id) % 3 != 0)  // a third of the pairs
        continue;
      const PlanResult r = planner.plan(from.pose, to.pose);
      ASSERT_TRUE(r.ok()) << r.message;
      EXPECT_EQ(r.planner, "grid") << r.message;
      expectWellFormed(r, from.pose, to.pose, config.interpolation_step);
      double worst = 0.0;
      EXPECT_TRUE(test::pathClear(*orchard.tree, r.path, config.collisionRadius(), 0.02, &worst))
          << "tree " << from.id << " -> " << to.id << ": closest approach " << worst;
      std::vector<Vec3> shortest;
      const double best = reference.length(Vec3{ from.pose.x, from.pose.y, from.pose.z },
                                           Vec3{ to.pose.x, to.pose.y, to.pose.z }, &shortest);
      ASSERT_TRUE(std::isfinite(best));
      std::vector<Pose> reference_path;
      for (const Vec3& v : shortest)
        reference_path.push_back(Pose{ v.x, v.y, v.z, 0.0 });
      EXPECT_TRUE(test::pathClear(*orchard.tree, reference_path, config.collisionRadius(), 0.02));
      EXPECT_LE(r.length, 1.05 * best) << "tree " << from.id << " -> " << to.id << ": " << r.length << " m vs "
                                        << best << " m";
      ++checked;
    }
  EXPECT_GE(checked, 8);
}

}  // namespace orchard_planner
