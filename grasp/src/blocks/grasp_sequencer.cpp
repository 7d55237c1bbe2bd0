#include "vsgrasp/grasp/blocks/grasp_sequencer.h"

namespace vsgrasp {

GraspSequencer::GraspSequencer(const SequencerParams& p) : c_(p) {}

void GraspSequencer::reset() {
  phase_ = Phase::Detect;
  phase_start_s_ = 0;
  lift_rest_s_.reset();
}

void GraspSequencer::enter(Phase p, double t_s) {
  phase_ = p;
  phase_start_s_ = t_s;
}

bool GraspSequencer::arrivalTimedOut(double t_s) const {
  return phase_ == Phase::Approach && t_s - phase_start_s_ > c_.arrival_timeout_s;
}

std::optional<Outcome> GraspSequencer::timedOut(double t_s) const {
  if (phase_ == Phase::Detect && t_s - phase_start_s_ > c_.detection_timeout_s) return Outcome::ObjectNotDetected;
  if (c_.gripper_tracked && arrivalTimedOut(t_s)) return Outcome::GripperLost;
  return std::nullopt;
}

bool GraspSequencer::closeOnTimeout(double t_s) const { return !c_.gripper_tracked && arrivalTimedOut(t_s); }

bool GraspSequencer::verdictDue(double t_s, bool arm_moving) {
  if (phase_ == Phase::Close) return t_s - phase_start_s_ >= c_.close_time_s;
  if (phase_ != Phase::Lift) return false;
  if (arm_moving && t_s - phase_start_s_ < c_.lift_motion_timeout_s) return false;
  if (!lift_rest_s_) lift_rest_s_ = t_s;
  return t_s - *lift_rest_s_ >= c_.lift_hold_s;
}

SequencerDecision GraspSequencer::decide(const RefereeVerdict& v, const Eigen::Isometry3d& commanded_pose, double t_s) {
  SequencerDecision d;
  if (phase_ == Phase::Close) {
    if (v.knocked_over || !v.held_by_both_fingers) {
      d.outcome = Outcome::GraspingFailed;
    } else {
      Eigen::Isometry3d up = commanded_pose;
      up.translation().z() += c_.lift_height_m;
      d.lift_to = up;
      enter(Phase::Lift, t_s);
    }
  } else if (phase_ == Phase::Lift) {
    if (!v.lifted)
      d.outcome = Outcome::LiftingFailed;
    else
      d.outcome = v.touched_before_closing ? Outcome::ObjectTouched : Outcome::ObjectNotTouched;
  }
  if (d.outcome) enter(Phase::Done, t_s);
  return d;
}

}  // namespace vsgrasp
