#pragma once
// Eigen poses <-> geometry_msgs/Pose, shared by the bridge and the robot side.
#include <geometry_msgs/Pose.h>

#include <Eigen/Geometry>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

inline Eigen::Isometry3d toIsometry(const geometry_msgs::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  const Eigen::Quaterniond q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
  if (!(q.norm() > 0.5)) throw Error("pose with a zero quaternion");
  T.linear() = q.normalized().toRotationMatrix();
  return T;
}

inline geometry_msgs::Pose toPose(const Eigen::Isometry3d& T) {
  geometry_msgs::Pose p;
  p.position.x = T.translation().x(), p.position.y = T.translation().y(), p.position.z = T.translation().z();
  const Eigen::Quaterniond q(T.rotation());
  p.orientation.w = q.w(), p.orientation.x = q.x(), p.orientation.y = q.y(), p.orientation.z = q.z();
  return p;
}

}  // namespace vsgrasp
