#include "vsgrasp/grasp/grasp_judge.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "vsgrasp/clouds/config.h"

namespace vsgrasp {

const char* toString(JudgeParams::Toucher t) { return t == JudgeParams::Toucher::Gripper ? "gripper" : "arm"; }

JudgeParams parseJudgeParams(const ConfigNode& s) {
  JudgeParams p;
  p.touched_by = s.choice("touched_by", {"gripper", "arm"}) == "gripper" ? JudgeParams::Toucher::Gripper
                                                                         : JudgeParams::Toucher::Arm;
  p.knock_over_fails = s.flag("knock_over_fails");
  p.max_tilt_rad = s.number("max_tilt_rad", 1e-3, 3.15);
  p.max_push_m = s.number("max_push_m", 1e-3, 1.0);
  p.lift_success = s.choice("lift_success", {"held", "risen"}) == "held" ? JudgeParams::LiftSuccess::Held
                                                                         : JudgeParams::LiftSuccess::Risen;
  p.off_table_m = s.number("off_table_m", 0.0, 0.5);
  s.rejectUnknownKeys();
  return p;
}

GraspJudge::GraspJudge(const JudgeParams& p) : p_(p) {}

void GraspJudge::start(const JudgeObservation& first) {
  start_ = last_ = first;
  phase_ = Phase::Detect;
  touched_ = false;
  first_touch_.clear();
}

void GraspJudge::observe(const JudgeObservation& o) {
  last_ = o;
  if (phase_ != Phase::Approach) return;  // "touched" means before the gripper starts to close
  const bool touch = o.gripper_contact || (p_.touched_by == JudgeParams::Toucher::Arm && o.arm_contact);
  if (touch && !touched_) {
    char b[32];
    std::snprintf(b, sizeof b, " at %.3f s", o.t_s);
    first_touch_ = (o.toucher.empty() ? std::string("?") : o.toucher) + b;
  }
  touched_ = touched_ || touch;
}

double GraspJudge::tilt_rad() const {
  const double up = (last_.object_orientation * Eigen::Vector3d::UnitZ()).z();
  return std::acos(std::clamp(up, -1.0, 1.0));
}

double GraspJudge::pushed_m() const { return (last_.object_position - start_.object_position).head<2>().norm(); }

bool GraspJudge::objectKnockedOver() const {
  return p_.knock_over_fails && (tilt_rad() > p_.max_tilt_rad || pushed_m() > p_.max_push_m);
}

bool GraspJudge::heldByBothFingers() const { return last_.left_finger_contact && last_.right_finger_contact; }

double GraspJudge::objectRise_m() const { return last_.object_position.z() - start_.object_position.z(); }

bool GraspJudge::objectLifted(double success_height_m) const {
  if (p_.lift_success == JudgeParams::LiftSuccess::Held) return heldByBothFingers() && objectRise_m() > p_.off_table_m;
  return GraspReferee::objectLifted(success_height_m);
}

}  // namespace vsgrasp
