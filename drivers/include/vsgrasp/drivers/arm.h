#pragma once
// Arm and pan-tilt driver interfaces: what the grasp controller sees of the
// hardware. Implementations: the MuJoCo simulation (vsgrasp/sim/sim_arm.h)
// and, on a real robot, drivers over the arm's own controller and the mount.
//
// State is stamped with the clock of the camera frames (RgbdFrame::stamp_s),
// as ROS 2's hardware_interface stamps its state interfaces: the controller
// pairs a frame with the mount's pose at the frame's exposure, not at the
// moment it happens to ask (PanTiltHistory).
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "vsgrasp/clouds/error.h"

namespace vsgrasp {

// Joint angles in the arm's joint order (rad); any number of joints.
using JointVector = std::vector<double>;

struct ArmState {
  double stamp_s = 0;                                                // when the arm was measured (frame clock)
  JointVector commanded, measured;                                   // rad, one per joint
  Eigen::Isometry3d commanded_pose = Eigen::Isometry3d::Identity();  // gripper basis G in base, as commanded
  // The controller's estimate of where G is now (nominal kinematics of the
  // encoders): as inaccurate as the arm, it follows the motion.
  Eigen::Isometry3d estimated_pose = Eigen::Isometry3d::Identity();
  double gripper_width_m = 0;  // commanded inner opening
  bool moving = false;
  std::string fault;  // empty when healthy
};

// A pose the arm cannot reach (kinematics or joint limits): the command is
// refused and the arm keeps its previous one. Not a fault: the caller may try
// another pose.
class OutOfReach : public Error {
 public:
  using Error::Error;
};

class Arm {
 public:
  virtual ~Arm() = default;
  virtual std::string name() const = 0;
  virtual int joints() const = 0;
  // Throws vsgrasp::Error naming the arm when q.size() != joints().
  virtual void commandJoints(const JointVector& q) = 0;
  // Gripper basis G (see configs/robot.yaml) in the base frame, reached along
  // a straight line from the previous command. Throws OutOfReach when the
  // pose is out of reach (the arm keeps its previous command), vsgrasp::Error on a fault.
  virtual void commandPose(const Eigen::Isometry3d& T_base_gripper) = 0;
  virtual void commandGripper(double opening_m) = 0;
  virtual void stop() = 0;
  virtual ArmState state() const = 0;
};

struct PanTiltState {
  double stamp_s = 0;                                   // when measured (frame clock)
  Eigen::Vector2d commanded = Eigen::Vector2d::Zero();  // pan, tilt (rad)
  Eigen::Vector2d measured = Eigen::Vector2d::Zero();   // pan, tilt (rad)
  std::string fault;                                    // empty when healthy
};

class PanTilt {
 public:
  virtual ~PanTilt() = default;
  virtual std::string name() const = 0;
  virtual void command(double pan_rad, double tilt_rad) = 0;  // clipped to the limits
  virtual void stop() = 0;                                    // hold where it is now
  virtual PanTiltState state() const = 0;
  Eigen::Vector2d commanded() const { return state().commanded; }
  Eigen::Vector2d measured() const { return state().measured; }
};

}  // namespace vsgrasp
