#pragma once
// VisualServo: the correction law of the approach (paper section VI).
//   in:    the gripper's grasp centre as seen (VGG: the track; NVGG: the controller's
//          estimate), the controller's estimate, the current stop's target, whether it
//          is the last stop, whether the track is confident and has ever seen the
//          fingers, whether the arm moves, the commanded pose
//   out:   one command: none, stop (wait on uncertainty), move to a corrected pose,
//          on to the next stop (with the correction learnt so far), or close
//   state: settle frames since the arm came to rest, corrections at this stop, the
//          pending correction (halved when the arm refuses it), counters
// A correction is gain * (target - gripper), clipped to max_correction_m; one the
// arm refuses as out of reach is halved, up to reach_attempts tries, then this stop
// gives up on better (at the last one the arrival timeout decides).
// servo_while_moving (the paper): every confident frame, moving or not, the request is
// the stop's planned pose plus a correction that follows the seen error of the
// controller's estimate (nominal - gripper) as a first-order filter of time constant
// servo.moving_time_constant_s (each frame's step clipped as above); a new request goes
// out when it differs by more than servo.resend_threshold_m from the last one sent, or
// after a stop. With servo.moving_approach_speed_m_s > 0 the last stop's planned pose is
// not requested at once: the request leads the arm there from the previous stop at that
// speed, advancing only on confident frames (it waits with the arm), so the correction
// acts along the move (leadsTheLastStop: the task does not command that stop itself). On to the next stop within its tolerance (keeping the correction),
// close within tolerance_m at the last one. No settle frames, no max_corrections. A correction the arm
// refuses reach_attempts times at a stop before the last: no more requests there, and once the arm is at
// rest, on to the next stop with the part it took (as the stop-and-look servo gives up at a stop; otherwise
// the arm would stand at that stop, every request refused, until the timeout).
#include <Eigen/Geometry>

#include "vsgrasp/grasp/grasp_config.h"

namespace vsgrasp {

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
  double t_s = 0;  // the frame's time (servo_while_moving: the filter's time step)
  Eigen::Isometry3d commanded_pose = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d stop_pose = Eigen::Isometry3d::Identity();  // the current stop as planned (servo_while_moving)
  Eigen::Isometry3d previous_stop_pose = Eigen::Isometry3d::Identity();  // the one before it (the first: itself)
};

enum class ServoAction { None, Stop, MoveTo, NextStop, Close };

struct ServoCommand {
  ServoAction action = ServoAction::None;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // MoveTo: the corrected request
  Eigen::Vector3d correction = Eigen::Vector3d::Zero();    // NextStop: added to the next stop
  double error_m = -1;   // |target - gripper| when a correction was decided (Close: the final error)
  bool waiting = false;  // stopped, or at rest waiting for the fingers to show up
};

class VisualServo {
 public:
  // `visual`: the gripper input is a visual track (VGG), so corrections wait settle_frames.
  VisualServo(const GraspConfig& c, bool visual);
  void reset();  // a new approach: no corrections yet, counters zero
  ServoCommand step(const ServoInput& in);
  // The arm accepted the last MoveTo.
  void accepted();
  // The arm refused the last MoveTo as out of reach: the same correction halved, or
  // None when reach_attempts are used up (no more corrections at this stop).
  ServoCommand refused();

  // servo_while_moving with moving_approach_speed_m_s > 0: the requests lead the arm to the
  // last stop; on to it, the task must not command the stop itself.
  bool leadsTheLastStop() const { return c_.servo_while_moving && c_.moving_approach_speed_m_s > 0; }

  int corrections() const { return corrections_; }
  int waits() const { return waits_; }
  int unreachable() const { return unreachable_; }

 private:
  ServoCommand correct(const ServoInput& in, const Eigen::Vector3d& e);
  ServoCommand whileMoving(const ServoInput& in, double dt);  // dt: this frame's time step
  GraspConfig c_;
  int settle_frames_;
  int settle_ = 0, corrections_here_ = 0, attempt_ = 0;
  Eigen::Vector3d step_ = Eigen::Vector3d::Zero();
  Eigen::Isometry3d from_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d correction_ = Eigen::Vector3d::Zero();  // servo_while_moving: the filtered offset
  Eigen::Vector3d sent_ = Eigen::Vector3d::Zero();        // ... and the part of it the arm accepted
  double last_t_s_ = -1;
  double lead_m_ = 0;  // how far the request has led from the previous stop towards the last one
  bool stopped_ = false;  // servo_while_moving: the arm was stopped on uncertainty, the request must go out again
  bool out_of_reach_here_ = false;  // servo_while_moving: reach_attempts used up at this stop
  int corrections_ = 0, waits_ = 0, unreachable_ = 0;
};

}  // namespace vsgrasp
