#pragma once
// GraspSequencer: the task's phases (Detect, Approach, Close, Lift, Done), their
// timeouts, and the outcome from the referee's answers.
//   in:    the task time, whether the arm moves, the commanded pose, the referee's
//          answers when asked (verdictDue)
//   out:   the phase, a timeout's outcome, the lift command, the final outcome
//   state: the phase, when it began, when the lifted arm came to rest
#include <Eigen/Geometry>
#include <optional>

#include "vsgrasp/grasp/grasp_config.h"

namespace vsgrasp {

// What the referee says (GraspReferee, asked only when the sequencer needs it).
struct RefereeVerdict {
  bool knocked_over = false;
  bool held_by_both_fingers = false;
  bool touched_before_closing = false;
  double rise_m = 0;
  bool lifted = false;  // after the lift (GraspReferee::objectLifted)
};

struct SequencerDecision {
  std::optional<Outcome> outcome;            // the task ends
  std::optional<Eigen::Isometry3d> lift_to;  // command the arm here (the lift)
};

// grasp.yaml: the timeouts, close.* and lift.*.
struct SequencerParams {
  double detection_timeout_s = 0, arrival_timeout_s = 0;
  bool gripper_tracked = true;  // VGG; NVGG has no gripper track, and so cannot lose it
  double close_time_s = 0;
  double lift_height_m = 0, lift_hold_s = 0, lift_motion_timeout_s = 0;
};

class GraspSequencer {
 public:
  explicit GraspSequencer(const SequencerParams& p);
  void reset();  // Detect, from t = 0
  Phase phase() const { return phase_; }
  double phaseStart_s() const { return phase_start_s_; }
  void enter(Phase p, double t_s);
  // Detect past detection_timeout_s: ObjectNotDetected; Approach past arrival_timeout_s,
  // the gripper tracked: GripperLost (the paper: the tracking could not bring it there).
  std::optional<Outcome> timedOut(double t_s) const;
  // Approach past arrival_timeout_s without a gripper track (NVGG): the controller's
  // estimate is all there is, so the gripper closes where the arm is; the judge decides.
  bool closeOnTimeout(double t_s) const;
  // Whether the referee is to be asked now. Close: the closing time is over. Lift: the
  // arm has come to rest (or lift motion_timeout_s passed) and held up for hold_s.
  bool verdictDue(double t_s, bool arm_moving);
  // Close: knocked over or not held by both fingers -> GraspingFailed, else the lift
  // (commanded pose raised by height_m; the phase becomes Lift). Lift: lifted (the
  // referee's rule) -> ObjectTouched / ObjectNotTouched, else LiftingFailed.
  SequencerDecision decide(const RefereeVerdict& v, const Eigen::Isometry3d& commanded_pose, double t_s);

 private:
  bool arrivalTimedOut(double t_s) const;  // in the approach past arrival_timeout_s
  SequencerParams c_;
  Phase phase_ = Phase::Detect;
  double phase_start_s_ = 0;
  std::optional<double> lift_rest_s_;
};

}  // namespace vsgrasp
