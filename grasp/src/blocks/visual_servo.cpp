#include "vsgrasp/grasp/blocks/visual_servo.h"

#include <cmath>

namespace vsgrasp {

VisualServo::VisualServo(const GraspConfig& c, bool visual) : c_(c), settle_frames_(visual ? c.settle_frames : 0) {}

void VisualServo::reset() {
  settle_ = corrections_here_ = attempt_ = corrections_ = waits_ = unreachable_ = 0;
  correction_.setZero();
  sent_.setZero();
  last_t_s_ = -1;
  lead_m_ = 0;
  stopped_ = out_of_reach_here_ = false;
}

ServoCommand VisualServo::step(const ServoInput& in) {
  ServoCommand cmd;
  // One frame's time step, whether or not the servo acts on it: frames spent waiting do
  // not count towards the while-moving filter or the lead.
  const double dt = last_t_s_ < 0 ? 0.0 : std::max(0.0, in.t_s - last_t_s_);
  last_t_s_ = in.t_s;
  if (!in.seen) {
    // Not seen yet: the controller's estimate is all there is; the arm goes on to the
    // first stop and waits there for the fingers to show up.
    cmd.waiting = !in.arm_moving;
    return cmd;
  }
  if (!in.confident) {  // stop and wait for the filter to stabilise
    if (in.arm_moving) cmd.action = ServoAction::Stop, ++waits_, stopped_ = true;
    cmd.waiting = true;
    settle_ = 0;
    return cmd;
  }
  if (c_.servo_while_moving) return whileMoving(in, dt);
  if (in.arm_moving) {
    settle_ = 0;
    return cmd;
  }
  if (settle_frames_ > 0 && ++settle_ < settle_frames_) return cmd;  // let the track settle on the resting arm
  settle_ = 0;
  const Eigen::Vector3d e = in.target - in.gripper;
  const double tolerance = in.last_stop ? c_.tolerance_m : c_.waypoint_tolerance_m;
  const bool spent = corrections_here_ >= c_.max_corrections;
  const bool across = in.across_tolerance_m <= 0 || spent || std::abs(e.dot(in.across_axis)) <= in.across_tolerance_m;
  if ((e.norm() <= tolerance && across) || (!in.last_stop && spent)) {
    cmd.error_m = e.norm();
    if (in.last_stop) {
      cmd.action = ServoAction::Close;
    } else {  // on to the next stop, keeping the correction learnt so far
      cmd.action = ServoAction::NextStop;
      cmd.correction = in.nominal - in.gripper;
      corrections_here_ = 0;
    }
    return cmd;
  }
  if (!spent) return correct(in, e);
  return cmd;  // given up on better at the last stop: the arrival timeout decides
}

ServoCommand VisualServo::correct(const ServoInput& in, const Eigen::Vector3d& e) {
  step_ = c_.gain * e;
  if (step_.norm() > c_.max_correction_m) step_ *= c_.max_correction_m / step_.norm();
  from_ = in.commanded_pose;
  attempt_ = 0;
  ServoCommand cmd;
  cmd.action = ServoAction::MoveTo;
  cmd.pose = from_;
  cmd.pose.translation() += step_;
  cmd.error_m = e.norm();
  return cmd;
}

ServoCommand VisualServo::whileMoving(const ServoInput& in, double dt) {
  ServoCommand cmd;
  // The correction is a first-order filter of the seen offset of the controller's estimate
  // (nominal - gripper): frame-rate independent, and slower than the loop (the track's and
  // the arm's response), so the request does not chase the track's lag behind a fast move.
  // It is the controller's state, updated every confident frame whether or not a request
  // goes out: a residual below the resend threshold still builds up until one does.
  const double alpha = 1.0 - std::exp(-dt / c_.moving_time_constant_s);
  Eigen::Vector3d step = alpha * ((in.nominal - in.gripper) - correction_);
  if (step.norm() > c_.max_correction_m) step *= c_.max_correction_m / step.norm();
  correction_ += step;
  from_ = in.stop_pose;
  bool led_there = true;  // the request has reached the stop (always, when it does not lead)
  if (in.last_stop && leadsTheLastStop()) {
    const Eigen::Vector3d way = in.stop_pose.translation() - in.previous_stop_pose.translation();
    const double length = way.norm();
    lead_m_ = std::min(length, lead_m_ + c_.moving_approach_speed_m_s * dt);
    if (length > 0) from_.translation() = in.previous_stop_pose.translation() + way * (lead_m_ / length);
    led_there = lead_m_ >= length;
  }
  from_.translation() += sent_;
  // Close only once the request is the grasp pose itself: closing within tolerance of a
  // request still leading there would grasp that much short along the fingers.
  const Eigen::Vector3d e = in.target - in.gripper;
  const double tolerance = in.last_stop ? c_.tolerance_m : c_.waypoint_tolerance_m;
  if (out_of_reach_here_ && !in.last_stop) {
    // The correction cannot be taken here: no more requests at this stop; once the arm is
    // there (at rest), on with the part it took. Going on at once would cut the corner
    // from wherever the arm is to the next stop. The filter keeps the whole seen offset,
    // so the rest is tried again from the next stop's requests.
    if (in.arm_moving) return cmd;
    out_of_reach_here_ = false;
    cmd.error_m = e.norm();
    cmd.action = ServoAction::NextStop;
    cmd.correction = sent_;
    stopped_ = false;
    return cmd;
  }
  if (e.norm() <= tolerance && led_there) {
    cmd.error_m = e.norm();
    cmd.action = in.last_stop ? ServoAction::Close : ServoAction::NextStop;
    cmd.correction = correction_;
    sent_ = correction_;  // the next stop goes out with it
    stopped_ = out_of_reach_here_ = false;
    return cmd;
  }
  step_ = correction_ - sent_;
  cmd.pose = from_;
  cmd.pose.translation() += step_;
  if (!stopped_ && (cmd.pose.translation() - in.commanded_pose.translation()).norm() <= c_.resend_threshold_m) return cmd;
  attempt_ = 0;
  cmd.action = ServoAction::MoveTo;
  cmd.error_m = e.norm();
  return cmd;
}

void VisualServo::accepted() {
  ++corrections_, ++corrections_here_;
  if (c_.servo_while_moving) sent_ += step_, stopped_ = false;
}

ServoCommand VisualServo::refused() {
  ++unreachable_;
  ServoCommand cmd;
  if (++attempt_ >= c_.reach_attempts) {
    corrections_here_ = c_.max_corrections;  // no more at this stop
    out_of_reach_here_ = c_.servo_while_moving;
    return cmd;
  }
  step_ *= 0.5;
  cmd.action = ServoAction::MoveTo;
  cmd.pose = from_;
  cmd.pose.translation() += step_;
  return cmd;
}

}  // namespace vsgrasp
