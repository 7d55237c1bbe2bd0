// Servo law while_moving (the paper profile): every confident frame, moving or not, the
// request is the stop's planned pose plus a correction that follows the seen error of the
// controller's estimate (nominal - gripper) as a first-order filter of time constant
// time_constant_s (each frame's step clipped to servo.max_correction_m); a new request
// goes out when it differs by more than resend_threshold_m from the last one sent, or after
// a stop. With approach_speed_m_s > 0 the last stop's planned pose is not requested at once:
// the request leads the arm there from the previous stop at that speed, advancing only on
// confident frames (it waits with the arm), so the correction acts along the move. On to
// the next stop within its tolerance (keeping the correction), close within
// servo.tolerance_m at the last one. No settle frames, no stops between the pre-grasp stop
// and the grasp. A correction the arm refuses servo.reach_attempts times at a stop before
// the last: no more requests there, and once the arm is at rest, on to the next stop with
// the part it took (otherwise the arm would stand there, every request refused, until the
// timeout).
#include <cmath>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/grasp/servo_law.h"

namespace vsgrasp {

namespace {

struct WhileMovingParams {        // grasp.yaml servo.while_moving
  double time_constant_s = 0;     // the correction's first-order filter
  double approach_speed_m_s = 0;  // the request leads the arm to the last stop at this speed (0: at once)
  double resend_threshold_m = 0;  // smaller changes of the request are not sent
};

class WhileMoving : public ServoLaw {
 public:
  WhileMoving(const WhileMovingParams& p, const ServoParams& common) : p_(p), c_(common) {}
  void reset() override;
  ServoCommand step(const ServoInput& in, double dt_s) override;
  void waitedOnUncertainty(bool stopped) override { stopped_ = stopped_ || stopped; }
  void accepted(const Eigen::Vector3d& step) override { sent_ += step, stopped_ = false; }
  void outOfReach() override { out_of_reach_here_ = true; }
  bool stopsAlongApproach() const override { return false; }
  bool leadsTheLastStop() const override { return p_.approach_speed_m_s > 0; }

 private:
  // The request before this frame's correction: the stop (or the lead towards it) plus
  // what the arm accepted; `led_there`: the request has reached the stop.
  Eigen::Isometry3d uncorrected(const ServoInput& in, double dt_s, bool& led_there);
  WhileMovingParams p_;
  ServoParams c_;
  Eigen::Vector3d correction_ = Eigen::Vector3d::Zero();  // the filtered offset
  Eigen::Vector3d sent_ = Eigen::Vector3d::Zero();        // ... and the part of it the arm accepted
  double lead_m_ = 0;               // how far the request has led from the previous stop towards the last one
  bool stopped_ = false;            // the arm was stopped on uncertainty, the request must go out again
  bool out_of_reach_here_ = false;  // reach_attempts used up at this stop
};

void WhileMoving::reset() {
  correction_.setZero();
  sent_.setZero();
  lead_m_ = 0;
  stopped_ = out_of_reach_here_ = false;
}

Eigen::Isometry3d WhileMoving::uncorrected(const ServoInput& in, double dt_s, bool& led_there) {
  Eigen::Isometry3d from = in.stop_pose;
  led_there = true;  // always, when it does not lead
  if (in.last_stop && leadsTheLastStop()) {
    const Eigen::Vector3d way = in.stop_pose.translation() - in.previous_stop_pose.translation();
    const double length = way.norm();
    lead_m_ = std::min(length, lead_m_ + p_.approach_speed_m_s * dt_s);
    if (length > 0) from.translation() = in.previous_stop_pose.translation() + way * (lead_m_ / length);
    led_there = lead_m_ >= length;
  }
  from.translation() += sent_;
  return from;
}

ServoCommand WhileMoving::step(const ServoInput& in, double dt_s) {
  ServoCommand cmd;
  // The correction is a first-order filter of the seen offset of the controller's estimate
  // (nominal - gripper): frame-rate independent, and slower than the loop (the track's and
  // the arm's response), so the request does not chase the track's lag behind a fast move.
  // It is the controller's state, updated every confident frame whether or not a request
  // goes out: a residual below the resend threshold still builds up until one does.
  const double alpha = 1.0 - std::exp(-dt_s / p_.time_constant_s);
  Eigen::Vector3d step = alpha * ((in.nominal - in.gripper) - correction_);
  if (step.norm() > c_.max_correction_m) step *= c_.max_correction_m / step.norm();
  correction_ += step;
  bool led_there = true;
  const Eigen::Isometry3d from = uncorrected(in, dt_s, led_there);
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
  return requestUnlessUnchanged(from, correction_ - sent_, in, p_.resend_threshold_m, stopped_, e.norm());
}

}  // namespace

ServoLawMaker parseWhileMoving(const ConfigNode& s) {
  WhileMovingParams p;
  p.time_constant_s = s.number("time_constant_s", 0.01, 10.0);
  p.approach_speed_m_s = s.number("approach_speed_m_s", 0.0, 1.0);
  p.resend_threshold_m = s.number("resend_threshold_m", 0.0, 0.05);
  s.rejectUnknownKeys();
  return [p](const ServoParams& common, bool) { return std::make_unique<WhileMoving>(p, common); };
}

}  // namespace vsgrasp
