#pragma once
// The nominal kinematics SimArm computed with MuJoCo (mj_kinematics /
// mj_jacSite on a scratch mjData of the MJCF) until the URDF model
// (drivers/arm_kinematics.h, Orocos KDL) replaced it: `bench kinematics`' peer.
#include <Eigen/Geometry>
#include <vector>

#include "vsgrasp/sim/sim_arm.h"

struct mjModel_;
struct mjData_;

namespace vsgrasp {

class MujocoWorld;

class MujocoKinematics {
 public:
  MujocoKinematics(MujocoWorld& w, const ArmMotionParams& motion);
  ~MujocoKinematics();
  MujocoKinematics(const MujocoKinematics&) = delete;
  MujocoKinematics& operator=(const MujocoKinematics&) = delete;

  // The gripper_basis site's pose for joint angles q (rad).
  Eigen::Isometry3d forward(const Eigen::VectorXd& q);
  // Damped least squares from `seed` (rad), with SimArm's former elbow preference.
  Eigen::VectorXd inverse(const Eigen::Isometry3d& target, const Eigen::VectorXd& seed);

 private:
  Eigen::Isometry3d site() const;
  const mjModel_* m_;
  mjData_* d_;
  ArmMotionParams motion_;
  int site_, elbow_, qadr_[kArmJoints], dof_[kArmJoints];
  double lo_[kArmJoints], hi_[kArmJoints];
  std::vector<double> jacp_, jacr_;
};

}  // namespace vsgrasp
