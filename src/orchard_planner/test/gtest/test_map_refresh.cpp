#include <stdexcept>

#include <gtest/gtest.h>

#include "orchard_planner/map_refresh.h"

using orchard_planner::MapRefreshPolicy;

TEST(MapRefresh, FirstReadIsAlwaysDue)
{
  const MapRefreshPolicy policy(100.0, 0.1);
  EXPECT_TRUE(policy.due(0.0));
  EXPECT_FALSE(policy.hasRead());
}

TEST(MapRefresh, ShareOneAndNoIntervalReadsEveryTime)
{
  MapRefreshPolicy policy(0.0, 1.0);
  policy.recordRead(10.0, 15.0);
  EXPECT_DOUBLE_EQ(policy.interval(), 0.0);
  EXPECT_TRUE(policy.due(15.0));
}

TEST(MapRefresh, SlowReadsWaitInProportionToTheirCost)
{
  MapRefreshPolicy policy(0.0, 0.1);
  policy.recordRead(100.0, 110.0);  // 10 s: at most 10 % of the time -> 90 s between reads
  EXPECT_DOUBLE_EQ(policy.lastCost(), 10.0);
  EXPECT_NEAR(policy.interval(), 90.0, 1e-9);
  EXPECT_FALSE(policy.due(110.0 + 89.0));
  EXPECT_TRUE(policy.due(110.0 + 90.0));
  policy.recordRead(200.0, 200.2);  // a cheap read: the wait shrinks with it
  EXPECT_NEAR(policy.interval(), 1.8, 1e-9);
  EXPECT_TRUE(policy.due(202.0));
}

TEST(MapRefresh, MinimumIntervalHoldsForCheapReads)
{
  MapRefreshPolicy policy(5.0, 0.5);
  policy.recordRead(0.0, 1.0);
  EXPECT_DOUBLE_EQ(policy.interval(), 5.0);
  EXPECT_FALSE(policy.due(5.9));
  EXPECT_TRUE(policy.due(6.0));
}

TEST(MapRefresh, RefusesValuesOutsideTheirRanges)
{
  EXPECT_THROW(MapRefreshPolicy(-1.0, 0.5), std::invalid_argument);
  EXPECT_THROW(MapRefreshPolicy(0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(MapRefreshPolicy(0.0, 1.5), std::invalid_argument);
  EXPECT_NO_THROW(MapRefreshPolicy(0.0, 1.0));
}
