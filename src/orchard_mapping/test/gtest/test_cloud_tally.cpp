// The mapping node's cloud counters and log summary (cloud_tally.h), without ROS.
#include <gtest/gtest.h>

#include "orchard_mapping/cloud_tally.h"

using namespace orchard_mapping;

TEST(CloudTally, OutcomeOfAnInsertionByItsReason)
{
  EXPECT_EQ(insertionOutcome(""), CloudOutcome::kInserted);
  EXPECT_EQ(insertionOutcome("no finite point among 12 (every point is NaN or Inf)"), CloudOutcome::kWithoutPoints);
  EXPECT_EQ(insertionOutcome("row_step 10 is below width * point_step"), CloudOutcome::kMalformed);
  EXPECT_EQ(insertionOutcome("cloud has no finite point"), CloudOutcome::kMalformed);  // the prefix only
}

TEST(CloudTally, CountsEachOutcome)
{
  CloudTally tally;
  EXPECT_EQ(tally.dropped(CloudOutcome::kNoTransform), 1u);
  EXPECT_EQ(tally.dropped(CloudOutcome::kNoTransform), 2u);
  EXPECT_EQ(tally.dropped(CloudOutcome::kMalformed), 1u);
  EXPECT_EQ(tally.dropped(CloudOutcome::kWithoutPoints), 1u);
  EXPECT_EQ(tally.dropped(CloudOutcome::kInserted), 0u);  // not a drop
  const CloudCounters& c = tally.counters();
  EXPECT_EQ(c.clouds_dropped_tf, 2u);
  EXPECT_EQ(c.clouds_dropped_malformed, 1u);
  EXPECT_EQ(c.clouds_without_points, 1u);
  EXPECT_EQ(c.clouds_inserted, 0u);
}

TEST(CloudTally, SummaryEveryPeriodOverItsWindow)
{
  CloudTally tally(30.0);
  tally.start(100.0);
  EXPECT_FALSE(tally.inserted(1000, 0.002, 110.0));
  EXPECT_FALSE(tally.inserted(3000, 0.004, 129.9));
  tally.dropped(CloudOutcome::kMalformed);
  EXPECT_TRUE(tally.inserted(2000, 0.003, 130.0));  // 30 s after the start
  EXPECT_EQ(tally.counters().clouds_inserted, 3u);
  EXPECT_EQ(tally.counters().points_inserted, 6000u);
  EXPECT_DOUBLE_EQ(tally.counters().insert_seconds, 0.009);
  EXPECT_EQ(tally.takeSummary(130.0, 4242),
            "3 clouds in the last 30 s, 3.0 ms each (tf + conversion + insertion); 3 inserted, 1 malformed, 0 "
            "without tf, 0 without a valid point since start; 4242 nodes");
  // The next window starts at the summary; the counters since start go on.
  EXPECT_FALSE(tally.inserted(500, 0.001, 159.0));
  EXPECT_TRUE(tally.inserted(500, 0.003, 160.5));
  EXPECT_EQ(tally.takeSummary(160.5, 7),
            "2 clouds in the last 30 s, 2.0 ms each (tf + conversion + insertion); 5 inserted, 1 malformed, 0 "
            "without tf, 0 without a valid point since start; 7 nodes");
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
