#pragma once
// VisualServo: the correction of the approach (paper section VI) around a servo law
// (servo_law.h, chosen by the method profile's servo.law).
//   in:    the gripper's grasp centre as seen (VGG: the track; NVGG: the controller's
//          estimate), the controller's estimate, the current stop's target, whether it
//          is the last stop, whether the track is confident and has ever seen the
//          fingers, whether the arm moves, the commanded pose; after a MoveTo, the arm's
//          answer (MoveResult: taken or refused as out of reach)
//   out:   one command: none, stop (wait on uncertainty), move to a corrected pose,
//          on to the next stop (with the correction learnt so far), or close
//   state: the law's, the pending correction (halved when the arm refuses it), counters
// Every law shares: never seen, the arm goes on to the first stop and waits there; the
// track uncertain, a moving arm is stopped and the servo waits (paper: "the gripper stops
// and waits for the filter to stabilize"); a correction the arm refuses as out of reach is
// halved, up to reach_attempts tries, then the law is told it is out of reach at this stop.
#include <Eigen/Geometry>
#include <memory>
#include <string>

#include "vsgrasp/grasp/servo_law.h"

namespace vsgrasp {

// The arm's answer to a commanded pose.
struct MoveResult {
  bool accepted = true;
  std::string refusal;  // refused: why, as a fault would name it ("arm 'NAME': pose out of reach ...")
  static MoveResult taken() { return {}; }
  static MoveResult refused(std::string why) { return {false, std::move(why)}; }
};

class VisualServo {
 public:
  VisualServo(std::unique_ptr<ServoLaw> law, const ServoParams& p);
  void reset();  // a new approach: no corrections yet, counters zero
  ServoCommand step(const ServoInput& in);
  // The arm's answer to the last MoveTo: None when taken, or when refused reach_attempts
  // times (no more corrections at this stop); else the same correction halved.
  ServoCommand answer(const MoveResult& arm);

  bool stopsAlongApproach() const { return law_->stopsAlongApproach(); }
  // The requests lead the arm to the last stop; on to it, the task must not command the stop itself.
  bool leadsTheLastStop() const { return law_->leadsTheLastStop(); }

  int corrections() const { return corrections_; }
  int waits() const { return waits_; }
  int unreachable() const { return unreachable_; }

 private:
  std::unique_ptr<ServoLaw> law_;
  ServoParams p_;
  int attempt_ = 0;
  Eigen::Vector3d step_ = Eigen::Vector3d::Zero();
  Eigen::Isometry3d from_ = Eigen::Isometry3d::Identity();
  double last_t_s_ = -1;
  int corrections_ = 0, waits_ = 0, unreachable_ = 0;
};

}  // namespace vsgrasp
