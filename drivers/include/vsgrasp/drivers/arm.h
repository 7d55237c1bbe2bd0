#pragma once
// Arm and pan-tilt driver interfaces, and their simulated implementations.
//
// The simulated arm is deliberately inaccurate, like the paper's iARM: a
// commanded gripper pose is reached with an error that is fresh at every move
// (isotropic Gaussian, so |e| has mean sigma * 2 sqrt(2 / pi)) plus a slow
// drift (a bounded random walk). The controller's model stays nominal: it
// believes the commanded pose was reached.
#include <Eigen/Geometry>
#include <array>
#include <random>
#include <string>

namespace vsgrasp {

class MujocoWorld;
class ConfigNode;

constexpr int kArmJoints = 7;
using ArmJoints = std::array<double, kArmJoints>;

struct ArmState {
  ArmJoints commanded{}, measured{};    // rad
  Eigen::Isometry3d commanded_pose = Eigen::Isometry3d::Identity();  // gripper basis G in base, as commanded
  double gripper_width_m = 0;            // commanded inner opening
  bool moving = false;
  std::string fault;                     // empty when healthy
};

class Arm {
 public:
  virtual ~Arm() = default;
  virtual void commandJoints(const ArmJoints& q) = 0;
  // Gripper basis G (see configs/robot.yaml) in the base frame. Throws
  // vsgrasp::Error when the pose is out of reach.
  virtual void commandPose(const Eigen::Isometry3d& T_base_gripper) = 0;
  virtual void commandGripper(double opening_m) = 0;
  virtual void stop() = 0;
  virtual ArmState state() const = 0;
};

class PanTilt {
 public:
  virtual ~PanTilt() = default;
  virtual void command(double pan_rad, double tilt_rad) = 0;  // clipped to the limits
  virtual Eigen::Vector2d commanded() const = 0;
  virtual Eigen::Vector2d measured() const = 0;
};

struct ArmErrorParams {
  double sigma_m = 0.0188;     // per-axis std of the fresh error: mean |e| = 30 mm
  double drift_step_m = 0.002; // per-move random-walk step of the drift
  double drift_max_m = 0.01;   // drift bound
  std::uint64_t seed = 1;
  void validate() const;
};
ArmErrorParams parseArmErrorParams(const ConfigNode& section);

class SimArm : public Arm {
 public:
  SimArm(MujocoWorld& world, const ArmErrorParams& error);
  void commandJoints(const ArmJoints& q) override;
  void commandPose(const Eigen::Isometry3d& T_base_gripper) override;
  void commandGripper(double opening_m) override;
  void stop() override;
  ArmState state() const override;

  // Where the gripper basis really is (simulation ground truth).
  Eigen::Isometry3d truePose() const;
  // Nominal forward kinematics of joint angles (no error).
  Eigen::Isometry3d forward(const ArmJoints& q) const;
  // Nominal inverse kinematics (damped least squares from `seed`); throws when
  // the pose cannot be reached within 2 mm and 0.05 rad.
  ArmJoints inverse(const Eigen::Isometry3d& T, const ArmJoints& seed) const;
  const Eigen::Vector3d& lastError() const { return last_error_; }

 private:
  ArmJoints inverseFrom(const Eigen::Isometry3d& T, const ArmJoints& seed) const;
  MujocoWorld& world_;
  ArmErrorParams p_;
  std::mt19937_64 rng_;
  Eigen::Vector3d drift_ = Eigen::Vector3d::Zero(), last_error_ = Eigen::Vector3d::Zero();
  ArmState state_;
  int site_, qadr_[kArmJoints], dof_[kArmJoints], act_[kArmJoints], finger_act_[2];
};

class SimPanTilt : public PanTilt {
 public:
  explicit SimPanTilt(MujocoWorld& world);
  void command(double pan_rad, double tilt_rad) override;
  Eigen::Vector2d commanded() const override { return cmd_; }
  Eigen::Vector2d measured() const override;

 private:
  MujocoWorld& world_;
  Eigen::Vector2d cmd_ = Eigen::Vector2d::Zero(), lo_, hi_;
  int pan_act_, tilt_act_, pan_q_, tilt_q_;
};

}  // namespace vsgrasp
