// Servo law paper_proportional (the paper profile): the paper's "simple proportional
// action" (section VI) as written. Every frame the track is confident, moving or not, the
// commanded position is corrected by gain x the seen error:
//   request += gain x (target - where the seen gripper lands under the request)
// where the landing point is the request shifted by the seen offset of the gripper from
// the controller's estimate (gripper - nominal). At rest this is gain x (target -
// gripper), the plain proportional look-and-move; while the arm moves, the error of its
// current position would also hold the travel still to go, which the arm covers anyway
// and a correction must not add. Nothing else: no filter in time, no lead, no clipping,
// no waypoints between the pre-grasp stop and the grasp. On to the next stop within
// servo.waypoint_tolerance_m, close within servo.tolerance_m at the last one once the arm
// is at rest there. A refused correction (after VisualServo's halving) is dropped; the
// next frame tries again.
#include "vsgrasp/clouds/config.h"
#include "vsgrasp/grasp/servo_law.h"

namespace vsgrasp {

namespace {

struct PaperProportionalParams {  // grasp.yaml servo.paper_proportional
  double gain = 0;                // fraction of the seen error per confident frame
  double resend_threshold_m = 0;  // smaller changes of the request are not sent
};

class PaperProportional : public ServoLaw {
 public:
  PaperProportional(const PaperProportionalParams& p, const ServoParams& common) : p_(p), c_(common) {}
  void reset() override { correction_.setZero(), stopped_ = false; }
  ServoCommand step(const ServoInput& in, double dt_s) override;
  void waitedOnUncertainty(bool stopped) override { stopped_ = stopped_ || stopped; }
  void accepted(const Eigen::Vector3d& step) override { correction_ += step, stopped_ = false; }
  void outOfReach() override {}
  bool stopsAlongApproach() const override { return false; }
  bool leadsTheLastStop() const override { return false; }

 private:
  PaperProportionalParams p_;
  ServoParams c_;
  Eigen::Vector3d correction_ = Eigen::Vector3d::Zero();  // request - planned stop, as the arm took it
  bool stopped_ = false;  // the arm was stopped on uncertainty: the request must go out again
};

ServoCommand PaperProportional::step(const ServoInput& in, double) {
  ServoCommand cmd;
  const Eigen::Vector3d e = in.target - in.gripper;
  const double tolerance = in.last_stop ? c_.tolerance_m : c_.waypoint_tolerance_m;
  // Arrived: within the tolerance, and at the last stop with the arm at rest (the gripper
  // brought "to destination"; a track lagging a moving arm can pass through it).
  if (e.norm() <= tolerance && !(in.last_stop && in.arm_moving)) {
    cmd.error_m = e.norm();
    cmd.action = in.last_stop ? ServoAction::Close : ServoAction::NextStop;
    cmd.correction = correction_;  // the next stop goes out with it
    stopped_ = false;
    return cmd;
  }
  // Where the gripper lands under the request: the request's grasp centre (target +
  // correction) shifted by the seen offset of the gripper from the controller's estimate.
  const Eigen::Vector3d landing = in.target + correction_ + (in.gripper - in.nominal);
  Eigen::Isometry3d uncorrected = in.stop_pose;
  uncorrected.translation() += correction_;
  return requestUnlessUnchanged(uncorrected, p_.gain * (in.target - landing), in, p_.resend_threshold_m, stopped_,
                                e.norm());
}

}  // namespace

ServoLawMaker parsePaperProportional(const ConfigNode& s) {
  PaperProportionalParams p;
  p.gain = s.number("gain", 0.01, 1.0);
  p.resend_threshold_m = s.number("resend_threshold_m", 0.0, 0.05);
  s.rejectUnknownKeys();
  return [p](const ServoParams& common, bool) { return std::make_unique<PaperProportional>(p, common); };
}

}  // namespace vsgrasp
