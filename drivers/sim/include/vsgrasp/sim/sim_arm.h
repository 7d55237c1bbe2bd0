#pragma once
// The simulated arm and pan-tilt: the Arm and PanTilt driver interfaces on the
// MuJoCo world (configs/sim/grasp_scene.xml).
//
// The simulated arm is deliberately inaccurate, like the paper's iARM: a
// commanded gripper pose is reached with an error that is not repeatable
// (isotropic Gaussian, so |e| has mean sigma * 2 sqrt(2 / pi)) plus a slow
// drift (a bounded random walk). The error is renewed with every move, the
// more the longer the move: e <- rho e + sqrt(1 - rho^2) sigma n with
// rho = exp(-(d / correlation_length)^2), so a 1 cm correction keeps most of
// it (as backlash and cable stretch do) while moving across the workspace
// gives a fresh one. The controller's model stays nominal: it believes the
// commanded pose was reached.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "vsgrasp/clouds/catalog.h"
#include "vsgrasp/drivers/arm.h"
#include "vsgrasp/drivers/arm_kinematics.h"

namespace vsgrasp {

class MujocoWorld;
class ConfigNode;
class SimClock;

// The simulated arm has seven joints, j1..j7 (configs/sim/grasp_scene.xml).
constexpr int kArmJoints = 7;
using ArmJoints = std::array<double, kArmJoints>;
extern const std::array<const char*, kArmJoints> kArmJointNames;
// ... and their position actuators.
extern const std::array<const char*, kArmJoints> kArmActuatorNames;
ArmJoints toArmJoints(const JointVector& q, const std::string& who);  // throws naming `who` on a wrong size
JointVector toJointVector(const ArmJoints& q);

struct ArmErrorParams {
  double sigma_m = 0.0188;             // per-axis std of the fresh error: mean |e| = 30 mm
  double drift_step_m = 0.002;         // per-move random-walk step of the drift
  double drift_max_m = 0.01;           // drift bound
  double correlation_length_m = 0.15;  // move length over which the error renews
  double max_error_m = 0;              // the error vector is clipped to this length (0 = unbounded)
  // Per-axis std of the fresh orientation error (a rotation vector about the gripper basis,
  // renewed as the position's with rho, not clipped), degrees as in the world files.
  double orientation_error_deg = 0;
  std::uint64_t seed = 1;
  void validate() const;
};
ArmErrorParams parseArmErrorParams(const ConfigNode& section);

// How the simulated arm moves: each joint's servo set-point runs towards the
// commanded angle at a bounded speed (a joint-space interpolated trajectory,
// so small Cartesian steps stay close to straight lines), and the controller
// compensates gravity as the iARM's does.
struct ArmMotionParams {
  double max_joint_speed_rad_s = 1.0;
  bool gravity_compensation = true;
  // Redundancy resolution of the controller's IK: a null-space step of this gain
  // (rad per m of the elbow's Jacobian, per iteration) moves the elbow along
  // elbow_away (base frame); 0 = plain damped least squares.
  double elbow_preference_gain = 0.05;
  Eigen::Vector3d elbow_away = -Eigen::Vector3d::UnitY();
  // Joint-limit avoidance of the same IK (IkOptions::limit_gain, limit_margin_rad): rad per
  // iteration at a limit, and the distance from a limit where it starts; gain 0 = off.
  double joint_limit_gain = 0.05;
  double joint_limit_margin_rad = 0.3;
  // A pose requested mid-move within this distance (and 0.05 rad) of the running move's
  // goal bends that move (SimArm::blend) instead of starting a new line; 0 = never.
  double blend_distance_m = 0.05;
  // The controller's nominal kinematics (configs/robot/arm.urdf, sim.yaml arm.urdf), absolute.
  std::string urdf_path;
  // The gripper: robot.yaml's (loadSimConfig), the only place its opening is written;
  // the scene's fingers must match it (sceneGripperMismatches).
  GripperGeometry gripper;
  void validate() const;
};
ArmMotionParams parseArmMotionParams(const ConfigNode& section);

class SimArm : public Arm {
 public:
  SimArm(MujocoWorld& world, const ArmErrorParams& error, const ArmMotionParams& motion);
  ~SimArm() override;
  SimArm(const SimArm&) = delete;
  SimArm& operator=(const SimArm&) = delete;
  // Puts the arm at `q` at rest (kinematically), gripper open: a trial's start.
  void reset(const ArmJoints& q);
  std::string name() const override { return "sim arm"; }
  int joints() const override { return kArmJoints; }
  void commandJoints(const JointVector& q) override;
  void commandPose(const Eigen::Isometry3d& T_base_gripper) override;
  void commandGripper(double opening_m) override;
  void stop() override;
  ArmState state() const override;

  // Where the gripper basis really is (simulation ground truth).
  Eigen::Isometry3d truePose() const;
  // Nominal forward kinematics of joint angles (no error): the URDF's (ArmKinematics), not MuJoCo's.
  Eigen::Isometry3d forward(const ArmJoints& q) const;
  // Nominal inverse kinematics (damped least squares from `seed`); throws when
  // the pose cannot be reached within 2 mm and 0.05 rad.
  ArmJoints inverse(const Eigen::Isometry3d& T, const ArmJoints& seed) const;
  const Eigen::Vector3d& lastError() const { return last_error_; }
  // The last move's orientation error: the gripper basis turned by this rotation vector (rad).
  const Eigen::Vector3d& lastOrientationError() const { return last_turn_; }
  // The clock of the simulated world (sim_clock.h): every call first catches the physics up
  // with the controller's time. Null (the default): none.
  void setClock(SimClock* clock) { clock_ = clock; }

 private:
  ArmJoints inverseFrom(const Eigen::Isometry3d& T, const ArmJoints& seed, bool strict = true) const;
  void planLine(const Eigen::Isometry3d& to);
  bool blend(const Eigen::Isometry3d& to);
  void preStep();
  MujocoWorld& world_;
  ArmErrorParams p_;
  ArmMotionParams motion_;
  ArmJoints home_{0.0, 0.6, 0.0, 1.6, 0.0, 0.9, 0.0};  // the reset pose: an IK restart
  ArmJoints commanded_{}, target_{}, setpoint_{};      // commanded joints; servo set-points on their way there
  std::vector<ArmJoints> path_;                        // joint waypoints of a Cartesian straight line, next first
  std::vector<Eigen::Isometry3d> line_;                // ... and the poses they were solved for
  std::size_t next_waypoint_ = 0;
  ArmKinematics nominal_;  // the controller's model; MuJoCo is only the physical truth
  IkOptions ik_;
  int hook_;
  std::mt19937_64 rng_;
  Eigen::Vector3d drift_ = Eigen::Vector3d::Zero(), fresh_ = Eigen::Vector3d::Zero(),
                  last_error_ = Eigen::Vector3d::Zero(), turn_ = Eigen::Vector3d::Zero(),
                  last_turn_ = Eigen::Vector3d::Zero();
  SimClock* clock_ = nullptr;
  bool first_move_ = true;
  ArmState state_;
  int site_, qadr_[kArmJoints], dof_[kArmJoints], act_[kArmJoints], finger_act_[2];
};

class SimPanTilt : public PanTilt {
 public:
  // The set-points run towards the command at `max_speed_rad_s`.
  SimPanTilt(MujocoWorld& world, double max_speed_rad_s);
  ~SimPanTilt() override;
  SimPanTilt(const SimPanTilt&) = delete;
  SimPanTilt& operator=(const SimPanTilt&) = delete;
  std::string name() const override { return "sim pan-tilt"; }
  void command(double pan_rad, double tilt_rad) override;
  void stop() override;
  PanTiltState state() const override;
  void setClock(SimClock* clock) { clock_ = clock; }  // as SimArm::setClock

 private:
  MujocoWorld& world_;
  double speed_;
  Eigen::Vector2d cmd_ = Eigen::Vector2d::Zero(), setpoint_, lo_, hi_;
  int pan_act_, tilt_act_, pan_q_, tilt_q_, hook_;
  SimClock* clock_ = nullptr;
};

}  // namespace vsgrasp
