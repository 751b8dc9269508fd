// Quaternion -> matrix / yaw through tf2; zero and non-finite quaternions refused.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "orchard_plumbing/rotation.h"

namespace orchard_plumbing
{
TEST(Rotation, YawRoundTrips)
{
  for (double yaw : { 0.0, 0.5, 2.5, -3.0, 3.14 })
  {
    double back = 99.0;
    std::string why;
    ASSERT_TRUE(yawOf(quaternionFromYaw(yaw), &back, &why)) << why;
    EXPECT_NEAR(back, yaw, 1e-12);
  }
}

TEST(Rotation, UnnormalisedQuaternionIsNormalised)
{
  geometry_msgs::Quaternion q = quaternionFromYaw(1.0);
  q.z *= 3.0;
  q.w *= 3.0;
  tf2::Matrix3x3 R;
  std::string why;
  ASSERT_TRUE(rotationMatrix(q, &R, &why)) << why;
  EXPECT_NEAR(R[0][0], std::cos(1.0), 1e-12);
  EXPECT_NEAR(R[1][0], std::sin(1.0), 1e-12);
  EXPECT_NEAR(R[2][2], 1.0, 1e-12);
}

TEST(Rotation, ZeroAndNonFiniteAreRefused)
{
  geometry_msgs::Quaternion zero;
  tf2::Matrix3x3 R;
  double yaw;
  std::string why;
  EXPECT_TRUE(isZeroQuaternion(zero));
  EXPECT_FALSE(rotationMatrix(zero, &R, &why));
  EXPECT_NE(why.find("zero"), std::string::npos) << why;
  geometry_msgs::Quaternion nan = quaternionFromYaw(0.0);
  nan.x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(yawOf(nan, &yaw, &why));
  EXPECT_NE(why.find("not finite"), std::string::npos) << why;
}

}  // namespace orchard_plumbing
