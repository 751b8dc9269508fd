// gtest main for the core tests: OMPL's random seed fixed before any planner exists, OMPL quiet.
#include <gtest/gtest.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

int main(int argc, char** argv)
{
  ompl::RNG::setSeed(42);
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
