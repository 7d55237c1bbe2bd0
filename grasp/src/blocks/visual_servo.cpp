#include "vsgrasp/grasp/blocks/visual_servo.h"

#include <algorithm>

namespace vsgrasp {

VisualServo::VisualServo(std::unique_ptr<ServoLaw> law, const ServoParams& p) : law_(std::move(law)), p_(p) {}

void VisualServo::reset() {
  law_->reset();
  attempt_ = corrections_ = waits_ = unreachable_ = 0;
  last_t_s_ = -1;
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
    if (in.arm_moving) cmd.action = ServoAction::Stop, ++waits_;
    law_->waitedOnUncertainty(in.arm_moving);
    cmd.waiting = true;
    return cmd;
  }
  cmd = law_->step(in, dt);
  if (cmd.action == ServoAction::MoveTo) from_ = cmd.uncorrected, step_ = cmd.step, attempt_ = 0;
  return cmd;
}

ServoCommand VisualServo::answer(const MoveResult& arm) {
  ServoCommand cmd;
  if (arm.accepted) {
    ++corrections_;
    law_->accepted(step_);
    return cmd;
  }
  ++unreachable_;
  if (++attempt_ >= p_.reach_attempts) {
    law_->outOfReach();
    return cmd;
  }
  step_ *= 0.5;
  cmd.action = ServoAction::MoveTo;
  cmd.pose = from_;
  cmd.pose.translation() += step_;
  return cmd;
}

}  // namespace vsgrasp
