// Servo law stop_and_look (the vsgrasp profile): corrections only with the arm at rest,
// after settle_frames (VGG), gain x (target - gripper) clipped to servo.max_correction_m,
// at most max_corrections per stop, at stops approach.stop_spacing_m apart. On to the next
// stop within servo.waypoint_tolerance_m (and, in the enclosing stretch, the error across
// the opening within its tolerance) or once the corrections are spent, keeping the
// correction learnt so far; close within servo.tolerance_m at the last one. Spent at the
// last stop, the arrival timeout decides.
#include <cmath>

#include "vsgrasp/clouds/config.h"
#include "vsgrasp/grasp/servo_law.h"

namespace vsgrasp {

namespace {

struct StopAndLookParams {  // grasp.yaml servo.stop_and_look
  double gain = 0;          // fraction of (target - gripper) per correction
  int settle_frames = 0;    // frames at rest before a correction (VGG only)
  int max_corrections = 0;  // per stop, before giving up on better
};

class StopAndLook : public ServoLaw {
 public:
  StopAndLook(const StopAndLookParams& p, const ServoParams& common, bool visual)
      : p_(p), c_(common), settle_frames_(visual ? p.settle_frames : 0) {}
  void reset() override { settle_ = corrections_here_ = 0; }
  ServoCommand step(const ServoInput& in, double dt_s) override;
  void waitedOnUncertainty(bool) override { settle_ = 0; }
  void accepted(const Eigen::Vector3d&) override { ++corrections_here_; }
  void outOfReach() override { corrections_here_ = p_.max_corrections; }  // no more at this stop
  bool stopsAlongApproach() const override { return true; }
  bool leadsTheLastStop() const override { return false; }

 private:
  ServoCommand correct(const ServoInput& in, const Eigen::Vector3d& e) const;
  StopAndLookParams p_;
  ServoParams c_;
  int settle_frames_;
  int settle_ = 0, corrections_here_ = 0;
};

ServoCommand StopAndLook::step(const ServoInput& in, double) {
  ServoCommand cmd;
  if (in.arm_moving) {
    settle_ = 0;
    return cmd;
  }
  if (settle_frames_ > 0 && ++settle_ < settle_frames_) return cmd;  // let the track settle on the resting arm
  settle_ = 0;
  const Eigen::Vector3d e = in.target - in.gripper;
  const double tolerance = in.last_stop ? c_.tolerance_m : c_.waypoint_tolerance_m;
  const bool spent = corrections_here_ >= p_.max_corrections;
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

ServoCommand StopAndLook::correct(const ServoInput& in, const Eigen::Vector3d& e) const {
  ServoCommand cmd;
  cmd.step = p_.gain * e;
  if (cmd.step.norm() > c_.max_correction_m) cmd.step *= c_.max_correction_m / cmd.step.norm();
  cmd.action = ServoAction::MoveTo;
  cmd.uncorrected = in.commanded_pose;
  cmd.pose = cmd.uncorrected;
  cmd.pose.translation() += cmd.step;
  cmd.error_m = e.norm();
  return cmd;
}

}  // namespace

ServoLawMaker parseStopAndLook(const ConfigNode& s) {
  StopAndLookParams p;
  p.gain = s.number("gain", 0.01, 1.0);
  p.settle_frames = s.integer("settle_frames", 0, 100);
  p.max_corrections = s.integer("max_corrections", 1, 1000);
  s.rejectUnknownKeys();
  return [p](const ServoParams& common, bool visual) { return std::make_unique<StopAndLook>(p, common, visual); };
}

}  // namespace vsgrasp
