#pragma once
// GraspJudge: how a grasp trial ended, from what was observed of the object and
// the robot (the simulation's contacts and poses, or a recorded history). Pure:
// no simulator, so every outcome rule is testable on hand-made histories.
//   in:    the task's phases (onPhase), one observation per control step (observe)
//   out:   the GraspReferee answers the task's sequencer asks for
//   state: the object's start pose, the phase, whether and by what it was touched
// The rules are the world's (configs/worlds/NAME.yaml `judge`). The paper's: lifted
// is success, "touched" is contact between the gripper and the object before it
// closes. The harsh world's: contact with any arm link counts as a touch, and an
// object tilted or pushed past a limit before the lift is a failed grasp even if
// it is then lifted.
#include <Eigen/Geometry>
#include <string>

#include "vsgrasp/grasp/grasp_task.h"

namespace vsgrasp {

class ConfigNode;

struct JudgeParams {
  enum class Toucher { Gripper, Arm };
  // When the lift succeeded. Held (the paper: "the object falls while trying to lift it"
  // is the only lifting failure): both fingers still hold it, off the table by more than
  // off_table_m, however high. Risen (ours): held, and risen at least grasp.yaml
  // lift.success_height_m.
  enum class LiftSuccess { Held, Risen };
  Toucher touched_by = Toucher::Gripper;  // what counts as touching the object before closing
  bool knock_over_fails = false;          // a tilted or pushed object is a failed grasp
  double max_tilt_rad = 0.35;             // knock_over_fails: axis tilt past this
  double max_push_m = 0.06;               // knock_over_fails: base pushed farther than this
  LiftSuccess lift_success = LiftSuccess::Risen;
  double off_table_m = 0.01;  // Held: risen more than this (clear of the table)
};
// A world file's `judge` section; throws naming the file and field.
JudgeParams parseJudgeParams(const ConfigNode& section);
const char* toString(JudgeParams::Toucher t);  // "gripper" | "arm"

// One control step's view of the object and what touches it.
struct JudgeObservation {
  double t_s = 0;
  Eigen::Vector3d object_position = Eigen::Vector3d::Zero();  // base of its axis, base frame
  Eigen::Quaterniond object_orientation = Eigen::Quaterniond::Identity();
  bool gripper_contact = false;  // any part of the gripper (palm or fingers) touches the object
  bool arm_contact = false;      // any other arm link touches it
  bool left_finger_contact = false, right_finger_contact = false;
  std::string toucher;  // name of a body in contact (for the report), empty if none
};

class GraspJudge : public GraspReferee {
 public:
  explicit GraspJudge(const JudgeParams& p);
  // The object's pose before the trial (its rest on the table).
  void start(const JudgeObservation& first);
  void observe(const JudgeObservation& o);  // every control step, before onFrame

  void onPhase(Phase p) override { phase_ = p; }
  void onFrame() override {}
  bool touchedBeforeClosing() const override { return touched_; }
  bool objectKnockedOver() const override;
  bool heldByBothFingers() const override;
  double objectRise_m() const override;
  bool objectLifted(double success_height_m) const override;  // by params().lift_success

  double tilt_rad() const;                                        // of the last observation
  double pushed_m() const;                                        // horizontal distance from the start
  const std::string& firstTouch() const { return first_touch_; }  // "body at t s", empty if none
  const JudgeParams& params() const { return p_; }

 private:
  JudgeParams p_;
  Phase phase_ = Phase::Detect;
  JudgeObservation start_, last_;
  bool touched_ = false;
  std::string first_touch_;
};

}  // namespace vsgrasp
