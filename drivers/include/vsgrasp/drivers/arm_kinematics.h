#pragma once
// Nominal kinematics of a serial arm from its URDF (Orocos KDL behind the
// scenes): forward kinematics, Jacobians and the controller's inverse
// kinematics, independent of any simulator. Joints are a vector of any size,
// ordered from the base link to the tip link.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

namespace vsgrasp {

// The controller's IK: damped least squares on the tip pose, joint limits,
// and a redundancy preference that pushes one link (the elbow) along a
// direction in the task's null space.
struct IkOptions {
  int max_iterations = 200;
  double damping = 0.05;        // lambda of (J J^T + lambda^2 I)
  double max_step_rad = 0.2;    // per joint and iteration
  double converged_m = 2e-4;    // stop iterating below both ...
  double converged_rad = 2e-3;  // ... of these
  // strict: throw OutOfReach unless the result lies within accept_m and
  // accept_rad of the target; otherwise return the best effort.
  bool strict = true;
  double accept_m = 0.002, accept_rad = 0.05;
  // Elbow preference: each iteration adds N (gain * J_elbow^T away) with N the
  // tip task's null-space projector; rad per m of the elbow's Jacobian. 0 = off.
  double elbow_gain = 0.0;
  std::string elbow_link;                                  // a link of the chain; required when elbow_gain > 0
  Eigen::Vector3d elbow_away = -Eigen::Vector3d::UnitY();  // base frame, any length > 0
  // Joint-limit avoidance: a joint closer than limit_margin_rad to a limit is pushed
  // back by limit_gain * (penetration / margin) rad per iteration, in the same null
  // space. A joint that sits on its limit is clamped and the tip task loses that joint:
  // damped least squares then stalls short of poses the arm can reach. 0 = off.
  double limit_gain = 0.0;
  double limit_margin_rad = 0.3;
};

class ArmKinematics {
 public:
  // The chain from base_link to tip_link of the URDF at `urdf_path`. Throws
  // vsgrasp::Error naming the file on a missing or malformed URDF, naming the
  // link when it is unknown or the two links are not on one chain.
  static ArmKinematics fromUrdf(const std::string& urdf_path, const std::string& base_link,
                                const std::string& tip_link);
  ArmKinematics(const ArmKinematics&);
  ArmKinematics& operator=(const ArmKinematics&);
  ArmKinematics(ArmKinematics&&) noexcept;
  ArmKinematics& operator=(ArmKinematics&&) noexcept;
  ~ArmKinematics();

  int joints() const;
  const std::vector<std::string>& jointNames() const;
  const Eigen::VectorXd& lower() const;  // rad (m for prismatic joints); -inf when unlimited
  const Eigen::VectorXd& upper() const;
  const std::string& baseLink() const;
  const std::string& tipLink() const;

  // Tip link in the base link. Throws vsgrasp::Error on a wrong size or a non-finite angle.
  Eigen::Isometry3d forward(const Eigen::VectorXd& q) const;
  // Pose of any link of the chain (base ... tip) in the base link.
  Eigen::Isometry3d forward(const Eigen::VectorXd& q, const std::string& link) const;
  // 6 x joints(): linear (rows 0-2) and angular velocity (3-5) of the tip
  // origin, in the base frame.
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian(const Eigen::VectorXd& q) const;
  // 3 x joints(): velocity of a chain link's origin; zero columns for the
  // joints beyond it.
  Eigen::Matrix<double, 3, Eigen::Dynamic> positionJacobian(const Eigen::VectorXd& q, const std::string& link) const;

  // Joint angles putting the tip at `target`, iterating from `seed` (see
  // IkOptions). Throws OutOfReach (drivers/arm.h) when strict and not reached.
  Eigen::VectorXd inverse(const Eigen::Isometry3d& target, const Eigen::VectorXd& seed,
                          const IkOptions& options = {}) const;

 private:
  struct Impl;
  explicit ArmKinematics(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsgrasp
