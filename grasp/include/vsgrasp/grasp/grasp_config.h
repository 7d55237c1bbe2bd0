#pragma once
// The grasp task's vocabulary: its configuration (configs/grasp.yaml), the
// methods, phases and outcomes. Shared by the task and its blocks.
#include <Eigen/Core>
#include <map>
#include <string>

#include "vsgrasp/grasp/servo_law.h"

namespace vsgrasp {

// An axis-aligned box in the base frame (m); its faces are inside.
struct WorkspaceBox {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero(), max_m = Eigen::Vector3d::Zero();
  bool contains(const Eigen::Vector3d& p) const {  // false for NaN
    return (p.array() >= min_m.array()).all() && (p.array() <= max_m.array()).all();
  }
};

// configs/grasp.yaml is the one place of the defaults (with units and ranges):
// the fields here are value-initialised and the loader requires every one.
struct GraspConfig {
  double detection_timeout_s{}, arrival_timeout_s{};
  double pre_grasp_distance_m{}, pre_grasp_height_m{}, over_top_clearance_m{}, palm_clearance_m{},
      grasp_height_fraction{};
  double stop_spacing_m{};
  // Where the fingers pass the object (the enclosing stretch), stops at most this many times
  // the object's slack across the opening apart (0: off), and each stop there corrects until
  // the seen error across the opening is within across_slack_fraction of that slack.
  double enclosing_spacing_per_slack{}, across_slack_fraction{};
  double tolerance_m{}, waypoint_tolerance_m{}, max_uncertainty_m{};
  double max_correction_m{};
  int reach_attempts{};
  // Every implemented servo law, made from its own section servo.NAME (servo_law.h);
  // the method profile's servo.law (servo_law) picks one.
  std::map<std::string, ServoLawMaker> servo_laws;
  double unseen_before_search_s{};
  double close_margin_m{}, close_time_s{};
  double lift_height_m{}, lift_success_height_m{}, lift_hold_s{}, lift_motion_timeout_s{};
  bool camera_focus{};
  double camera_deadband_rad{};
  // Safety (issue 18): every commanded pose's grasp centre inside `workspace`, else refused
  // before it reaches the arm; no valid frame for watchdog_s: the arm is stopped; a frame
  // older than the mount's state by more than frame_max_age_s is late (not used).
  WorkspaceBox workspace;
  double watchdog_s{}, frame_max_age_s{};
  std::string faults;  // fault injection of simulated trials (grasp/fault_injection.h SPEC; "" none)
  // The method's switches: from a method profile (configs/profiles/, applyMethodProfile), not
  // grasp.yaml. Value-initialised they are our method (the vsgrasp profile); set, the paper's.
  bool finger_spaces_at_estimate{};  // E1/E2 at the controller's estimate, not shifted by the tracked offset
  bool constant_search_margin{};     // the finger spaces' margin stays epsilon however long the fingers are unseen
  std::string servo_law = "stop_and_look";  // servo.law: a key of servo_laws
  bool finger_position_pixel_mean{};        // a finger at the mean of its superpixel's points, without the seen-faces
                                            // correction
  bool arm_pose_on_arrival{};  // the track and the servo pair a frame with the arm's state read when it arrives,
                               // not with its estimated pose at the frame's exposure
};
GraspConfig loadGraspConfig(const std::string& grasp_yaml);  // throws naming file and field

enum class GraspMethod { NVGG, VGG };
const char* toString(GraspMethod m);
GraspMethod parseGraspMethod(const std::string& s);  // "vgg" | "nvgg"

// The paper's six outcomes, plus "error" (a fault: dead camera, failed arm command) and
// "stopped by watchdog" (no valid frame for watchdog_s: the arm was stopped).
enum class Outcome {
  ObjectNotDetected,
  GripperLost,
  GraspingFailed,
  LiftingFailed,
  ObjectTouched,
  ObjectNotTouched,
  Error,
  WatchdogStop
};
const char* toString(Outcome o);             // "object not detected", ...
Outcome parseOutcome(const std::string& s);  // inverse of toString; throws vsgrasp::Error on an unknown name
bool isSuccess(Outcome o);                   // the object was lifted
constexpr int kOutcomes = 8;

enum class Phase { Detect, Approach, Close, Lift, Done };
const char* toString(Phase p);

}  // namespace vsgrasp
