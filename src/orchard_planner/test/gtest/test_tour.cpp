// Tour ordering (snake by lane, nearest neighbour + 2-opt) and planning a whole tour.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "brute_force.h"
#include "orchard_planner/synthetic_map.h"
#include "orchard_planner/tour.h"

namespace orchard_planner
{
namespace
{
/// lanes x per_lane waypoints, lane l along a line at across = 4 l, along = 1.5 i, rotated by angle.
std::vector<TourWaypoint> grid(int lanes, int per_lane, double angle)
{
  std::vector<TourWaypoint> w;
  for (int l = 0; l < lanes; ++l)
    for (int i = 0; i < per_lane; ++i)
    {
      const double along = 1.5 * i, across = 4.0 * l;
      TourWaypoint t;
      t.pose.x = along * std::cos(angle) - across * std::sin(angle);
      t.pose.y = along * std::sin(angle) + across * std::cos(angle);
      t.pose.z = 1.0;
      t.lane = l;
      t.id = l * 100 + i;
      w.push_back(t);
    }
  return w;
}

bool isPermutation(const std::vector<std::size_t>& order, std::size_t n)
{
  std::vector<std::size_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  if (sorted.size() != n)
    return false;
  for (std::size_t i = 0; i < n; ++i)
    if (sorted[i] != i)
      return false;
  return true;
}

std::vector<int> ids(const std::vector<TourWaypoint>& w, const std::vector<std::size_t>& order)
{
  std::vector<int> out;
  for (std::size_t i : order)
    out.push_back(w[i].id);
  return out;
}
}  // namespace

TEST(Tour, SnakeOrderLaneByLane)
{
  for (double angle : { 0.0, 0.7, -2.0 })
  {
    std::vector<TourWaypoint> w = grid(3, 4, angle);
    std::mt19937 rng(3);
    std::shuffle(w.begin(), w.end(), rng);
    // Start just before lane 0's first waypoint (along = -2).
    const Vec3 start{ -2.0 * std::cos(angle), -2.0 * std::sin(angle), 1.0 };
    const std::vector<std::size_t> order = snakeOrder(w, start);
    ASSERT_TRUE(isPermutation(order, w.size()));
    const std::vector<int> expect = { 0, 1, 2, 3, 103, 102, 101, 100, 200, 201, 202, 203 };
    EXPECT_EQ(ids(w, order), expect) << "angle " << angle;
  }
}

TEST(Tour, SnakeStartsAtTheNearestEnd)
{
  const std::vector<TourWaypoint> w = grid(3, 4, 0.0);
  // Near the far end of the last lane: the snake runs backwards from lane 2.
  const std::vector<std::size_t> order = snakeOrder(w, Vec3{ 6.0, 9.0, 1.0 });
  const std::vector<int> expect = { 203, 202, 201, 200, 100, 101, 102, 103, 3, 2, 1, 0 };
  EXPECT_EQ(ids(w, order), expect);
}

TEST(Tour, SnakeWithOneWaypointPerLane)
{
  std::vector<TourWaypoint> w = grid(4, 1, 0.0);
  const std::vector<std::size_t> order = snakeOrder(w, Vec3{ 0.0, -1.0, 1.0 });
  EXPECT_EQ(ids(w, order), (std::vector<int>{ 0, 100, 200, 300 }));
  EXPECT_TRUE(snakeOrder({}, Vec3{}).empty());
}

TEST(Tour, NearestNeighbourAndTwoOptVisitEveryWaypointOnce)
{
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.0, 20.0);
  std::vector<TourWaypoint> w(40);
  for (std::size_t i = 0; i < w.size(); ++i)
    w[i].pose = Pose{ u(rng), u(rng), 1.0, 0.0 }, w[i].id = static_cast<int>(i);
  const Vec3 start{ 0.0, 0.0, 1.0 };
  std::vector<std::size_t> order = nearestNeighbourOrder(w, start);
  ASSERT_TRUE(isPermutation(order, w.size()));
  const double nn = straightTourLength(w, start, order, false);
  twoOpt(w, start, false, 100, &order);
  ASSERT_TRUE(isPermutation(order, w.size()));
  const double opt = straightTourLength(w, start, order, false);
  EXPECT_LE(opt, nn + 1e-9);
  // 2-opt local optimum: no single reversal improves the tour any more.
  std::vector<std::size_t> again = order;
  EXPECT_EQ(twoOpt(w, start, false, 100, &again), 1);
  EXPECT_EQ(again, order);
}

TEST(Tour, TwoOptFindsTheSnakeOnAGrid)
{
  const std::vector<TourWaypoint> w = grid(3, 4, 0.0);
  const Vec3 start{ -1.5, 0.0, 1.0 };
  TourConfig config;
  config.ordering = "tsp";
  std::vector<std::size_t> order;
  ASSERT_EQ(orderWaypoints(w, start, config, &order), "");
  ASSERT_TRUE(isPermutation(order, w.size()));
  const double snake = straightTourLength(w, start, snakeOrder(w, start), false);
  EXPECT_LE(straightTourLength(w, start, order, false), snake + 1e-9);
}

TEST(Tour, ConfigValidationAndGivenOrder)
{
  TourConfig config;
  EXPECT_EQ(config.validate(), "");
  config.ordering = "random";
  EXPECT_NE(config.validate().find("ordering"), std::string::npos);
  config.ordering = "given";
  const std::vector<TourWaypoint> w = grid(2, 3, 0.0);
  std::vector<std::size_t> order;
  ASSERT_EQ(orderWaypoints(w, Vec3{}, config, &order), "");
  EXPECT_EQ(order, (std::vector<std::size_t>{ 0, 1, 2, 3, 4, 5 }));
  config.two_opt_max_passes = -1;
  EXPECT_NE(config.validate().find("two_opt_max_passes"), std::string::npos);
}

// A whole tour on a synthetic orchard: every segment planned and collision-free; a waypoint
// inside a crown is skipped and the tour goes on from the last reached pose.
TEST(Tour, PlansEverySegmentOfAnOrchardTour)
{
  OrchardSpec spec;
  spec.rows = 3;
  spec.trees_per_row = 4;
  spec.resolution = 0.1;
  spec.seed = 5;
  const Orchard orchard = makeOrchard(spec);
  Planner planner;
  ASSERT_EQ(planner.setMap(*orchard.tree), "");
  std::vector<TourWaypoint> waypoints = orchard.collection;
  ASSERT_EQ(waypoints.size(), 12u);
  for (const TourWaypoint& w : waypoints)
    ASSERT_TRUE(planner.isValid(Vec3{ w.pose.x, w.pose.y, w.pose.z })) << "waypoint " << w.id;
  TourConfig config;
  config.return_to_start = true;
  TourResult tour = planTour(planner, orchard.home, waypoints, config);
  ASSERT_EQ(tour.error, "");
  ASSERT_TRUE(isPermutation(tour.order, waypoints.size()));
  EXPECT_EQ(tour.segments.size(), waypoints.size() + 1);
  EXPECT_EQ(tour.failed, 0u);
  EXPECT_TRUE(tour.skipped.empty());
  EXPECT_GE(tour.total_length, tour.straight_length - 1e-9);
  EXPECT_GT(tour.total_planning_time, 0.0);
  for (const TourSegment& s : tour.segments)
    EXPECT_TRUE(test::pathClear(*orchard.tree, s.result.path, planner.config().collisionRadius(), 0.05));
  // Lanes: rows 0+1 share lane 1, row 2 is seen from lane 3; the snake does lane 1, then lane 3.
  for (std::size_t k = 0; k < tour.order.size(); ++k)
    EXPECT_EQ(waypoints[tour.order[k]].lane, k < 8 ? 1 : 3);

  // Waypoint 5 moved into its tree's crown: refused, skipped, the rest still flown.
  const SyntheticTree& t = orchard.trees[5];
  waypoints[5].pose = Pose{ t.x, t.y, 0.5 * (spec.crown_base + t.height), 0.0 };
  tour = planTour(planner, orchard.home, waypoints, config);
  ASSERT_EQ(tour.error, "");
  EXPECT_EQ(tour.failed, 1u);
  ASSERT_EQ(tour.skipped.size(), 1u);
  EXPECT_EQ(tour.skipped[0], 5u);
  EXPECT_EQ(tour.succeeded, waypoints.size());  // 11 waypoints + the return
  for (const TourSegment& s : tour.segments)
  {
    if (s.to == 5)
    {
      EXPECT_EQ(s.result.status, PlanStatus::GOAL_IN_COLLISION);
    }
    else
    {
      EXPECT_TRUE(s.result.ok()) << s.result.message;
    }
  }
}

}  // namespace orchard_planner
