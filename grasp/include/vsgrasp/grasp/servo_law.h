#pragma once
// ServoLaw: how the approach corrects the arm's request from what the camera sees
// (paper section VI), one law per file in grasp/src/servo_laws/, chosen by name in the
// method profile (servo.law) and parameterised by its own section of grasp.yaml
// (servo.NAME). The block around it (VisualServo) does what every law shares: it
// waits while the fingers were never seen, stops a moving arm and waits while the track
// is uncertain, halves a correction the arm refuses (servo.reach_attempts tries) and
// counts. The law decides the rest, on confident frames only.
//
// A new law: its file NAME.cpp in grasp/src/servo_laws/ (a params struct parsed from
// its ConfigNode, a ServoLaw subclass, a parse function returning a ServoLawMaker), one
// line in registry.cpp, and its section servo.NAME in configs/grasp.yaml (docs/extending.md).
#include <Eigen/Geometry>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace vsgrasp {

class ConfigNode;

struct ServoInput {
  Eigen::Vector3d gripper = Eigen::Vector3d::Zero();  // base frame
  Eigen::Vector3d nominal = Eigen::Vector3d::Zero();  // the controller's estimate of the same point
  Eigen::Vector3d target = Eigen::Vector3d::Zero();   // the current stop's grasp centre
  // Stop and look, in the enclosing stretch: the seen error along `across_axis` (x_G) must
  // also be within across_tolerance_m before the arm goes on or closes (0 = no such test;
  // waived once max_corrections are spent at the stop).
  Eigen::Vector3d across_axis = Eigen::Vector3d::UnitX();
  double across_tolerance_m = 0;
  bool last_stop = false;
  bool confident = true;  // the track's uncertainty is within max_uncertainty_m
  bool seen = true;       // the fingers have been seen at least once (NVGG: always)
  bool arm_moving = false;
  double t_s = 0;  // the frame's time (while_moving: the filter's time step)
  Eigen::Isometry3d commanded_pose = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d stop_pose = Eigen::Isometry3d::Identity();           // the current stop as planned (while_moving)
  Eigen::Isometry3d previous_stop_pose = Eigen::Isometry3d::Identity();  // the one before it (the first: itself)
};

enum class ServoAction { None, Stop, MoveTo, NextStop, Close };

struct ServoCommand {
  ServoAction action = ServoAction::None;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // MoveTo: the corrected request
  // MoveTo from a law: pose = uncorrected + step; a refused step is halved (VisualServo).
  Eigen::Isometry3d uncorrected = Eigen::Isometry3d::Identity();
  Eigen::Vector3d step = Eigen::Vector3d::Zero();
  Eigen::Vector3d correction = Eigen::Vector3d::Zero();  // NextStop: added to the next stop
  double error_m = -1;   // |target - gripper| when a correction was decided (Close: the final error)
  bool waiting = false;  // stopped, or at rest waiting for the fingers to show up
};

// What every law shares (grasp.yaml servo.*).
struct ServoParams {
  double tolerance_m = 0;           // the last stop: close within this
  double waypoint_tolerance_m = 0;  // a stop before it: on to the next within this
  double max_correction_m = 0;      // one correction step is clipped to this length
  int reach_attempts = 1;           // tries of a refused correction, each half the last
};

class ServoLaw {
 public:
  virtual ~ServoLaw() = default;
  virtual void reset() = 0;  // a new approach
  // A confident frame of a track that has seen the fingers; dt_s: time since the last frame.
  virtual ServoCommand step(const ServoInput& in, double dt_s) = 0;
  // The track was uncertain this frame; `stopped`: the arm was moving and has been stopped.
  virtual void waitedOnUncertainty(bool stopped) = 0;
  // The arm took the last MoveTo with this step (halved by refusals before).
  virtual void accepted(const Eigen::Vector3d& step) = 0;
  // The arm refused the last MoveTo reach_attempts times: none of it at this stop.
  virtual void outOfReach() = 0;
  // The approach plan: false for one move from the pre-grasp stop to the grasp.
  virtual bool stopsAlongApproach() const = 0;
  // The law's requests lead the arm to the last stop: the task must not command it itself.
  virtual bool leadsTheLastStop() const = 0;
};

// A law's request: MoveTo `uncorrected` + `step`, unless it is within resend_threshold_m
// of what the arm was last sent (in.commanded_pose) and the arm was not stopped since
// (`resend`); then None, with the pose filled in. error_m: |target - gripper| now.
inline ServoCommand requestUnlessUnchanged(const Eigen::Isometry3d& uncorrected, const Eigen::Vector3d& step,
                                           const ServoInput& in, double resend_threshold_m, bool resend,
                                           double error_m) {
  ServoCommand cmd;
  cmd.uncorrected = uncorrected;
  cmd.step = step;
  cmd.pose = uncorrected;
  cmd.pose.translation() += step;
  if (!resend && (cmd.pose.translation() - in.commanded_pose.translation()).norm() <= resend_threshold_m) return cmd;
  cmd.action = ServoAction::MoveTo;
  cmd.error_m = error_m;
  return cmd;
}

// Makes a law for one task; `visual`: the gripper input is a visual track (VGG).
using ServoLawMaker = std::function<std::unique_ptr<ServoLaw>(const ServoParams&, bool visual)>;

// The registry (grasp/src/servo_laws/registry.cpp).
std::vector<std::string> servoLawNames();  // every registered name
// Throws vsgrasp::Error naming `key` of `node` (e.g. profile servo.law) for a name that is
// not registered, listing the known laws.
void checkServoLaw(const std::string& name, const ConfigNode& node, const std::string& key);
// Every law parsed from its section servo.NAME of grasp.yaml (each required).
std::map<std::string, ServoLawMaker> parseServoLaws(const ConfigNode& servo);

}  // namespace vsgrasp
