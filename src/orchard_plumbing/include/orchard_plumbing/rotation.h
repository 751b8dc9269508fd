// Quaternions of ROS messages -> rotation matrices and yaw, through tf2, for every package. A zero
// or non-finite quaternion has no rotation: it is refused with the reason, never normalised into
// NaN. Header-only (tf2's LinearMath is inline).
#pragma once

#include <cmath>
#include <sstream>
#include <string>

#include <geometry_msgs/Quaternion.h>
#include <tf2/LinearMath/Matrix3x3.h>
#include <tf2/LinearMath/Quaternion.h>

namespace orchard_plumbing
{
// "" when `q` is a rotation (finite, not zero; any length, tf2 normalises), else the reason.
inline std::string checkQuaternion(const geometry_msgs::Quaternion& q)
{
  if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z) || !std::isfinite(q.w))
  {
    std::ostringstream s;
    s << "quaternion (x " << q.x << ", y " << q.y << ", z " << q.z << ", w " << q.w << ") is not finite";
    return s.str();
  }
  if (!(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w > 1e-12))
    return "quaternion is zero (x = y = z = w = 0): no rotation";
  return "";
}

inline bool isZeroQuaternion(const geometry_msgs::Quaternion& q)
{
  return q.x == 0.0 && q.y == 0.0 && q.z == 0.0 && q.w == 0.0;
}

// Rotation matrix of `q` (normalised). False and *why for a zero or non-finite quaternion.
inline bool rotationMatrix(const geometry_msgs::Quaternion& q, tf2::Matrix3x3* rotation, std::string* why)
{
  *why = checkQuaternion(q);
  if (!why->empty())
    return false;
  tf2::Quaternion tq(q.x, q.y, q.z, q.w);
  tq.normalize();
  rotation->setRotation(tq);
  return true;
}

// Yaw (rad, about z) of `q`. False and *why for a zero or non-finite quaternion.
inline bool yawOf(const geometry_msgs::Quaternion& q, double* yaw, std::string* why)
{
  *why = checkQuaternion(q);
  if (!why->empty())
    return false;
  tf2::Quaternion tq(q.x, q.y, q.z, q.w);
  tq.normalize();
  double roll, pitch;
  tf2::Matrix3x3(tq).getRPY(roll, pitch, *yaw);
  return true;
}

// The rotation by `yaw` (rad) about z.
inline geometry_msgs::Quaternion quaternionFromYaw(double yaw)
{
  tf2::Quaternion tq;
  tq.setRPY(0.0, 0.0, yaw);
  geometry_msgs::Quaternion q;
  q.x = tq.x();
  q.y = tq.y();
  q.z = tq.z();
  q.w = tq.w();
  return q;
}

}  // namespace orchard_plumbing
