// Message converters of the node, without a ROS master.
#include <cmath>

#include <gtest/gtest.h>

#include "orchard_planner/planner_node.h"

namespace orchard_planner
{
TEST(Conversions, PathMessageCarriesPositionsAndYaw)
{
  const std::vector<Pose> path = { Pose{ 0, 0, 1, 0.0 }, Pose{ 1, 2, 1.5, 2.5 }, Pose{ 2, 2, 1.5, -3.0 } };
  const nav_msgs::Path msg = toPathMsg(path, "map", ros::Time(5.0));
  ASSERT_EQ(msg.poses.size(), 3u);
  EXPECT_EQ(msg.header.frame_id, "map");
  EXPECT_EQ(msg.poses[1].header.frame_id, "map");
  for (std::size_t i = 0; i < path.size(); ++i)
  {
    const Pose back = fromPoseMsg(msg.poses[i].pose);
    EXPECT_DOUBLE_EQ(back.x, path[i].x);
    EXPECT_DOUBLE_EQ(back.y, path[i].y);
    EXPECT_DOUBLE_EQ(back.z, path[i].z);
    EXPECT_NEAR(back.yaw, path[i].yaw, 1e-12);
  }
}

TEST(Conversions, ZeroQuaternionMeansYawZero)
{
  geometry_msgs::Pose p;
  p.position.x = 1.0;
  EXPECT_EQ(fromPoseMsg(p).yaw, 0.0);
}

}  // namespace orchard_planner

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
